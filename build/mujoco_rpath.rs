// Shared build script of every crate whose binaries or tests link MuJoCo (`build = "../../build/mujoco_rpath.rs"`).
// Writes MuJoCo's library folder into the RUNPATH of every binary and test that links this crate,
// so that nothing needs LD_LIBRARY_PATH. The folder comes from MUJOCO_DYNAMIC_LINK_DIR, which
// .cargo/config.toml sets to third_party/mujoco-3.17.0/lib (made by scripts/setup-mujoco.sh).
fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo::rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
