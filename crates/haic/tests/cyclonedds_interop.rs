//! `haic deploy` and `haic sim-bridge` against the real CycloneDDS (the DDS of the Unitree SDKs,
//! Debian's 0.10.2), on loopback (interface `lo`, a domain other than 0). The CycloneDDS side is
//! `hg_peer`, a C program built from our own IDL of the unitree_hg messages by
//! `scripts/build-cyclonedds-peer.sh`; it computes the SDK's CRC over the C structs.
//!
//! * deploy vs a CycloneDDS robot: every command CRC-valid and echoing `mode_machine` 5 (none
//!   sent before the first state); after 20 quits from Hold (alternately `q` and SIGINT) the
//!   robot's last command is Damping, and it received a stream of them; the stale-state rule
//!   (Damping 100–250 ms after the states stop) and states with a wrong CRC (treated as missing:
//!   Damping as well).
//! * sim-bridge vs a CycloneDDS controller: every state CRC-valid with `mode_machine` 5; commands
//!   with a valid CRC are accepted, those with a wrong one rejected (the bridge's summary).
//!
//! Where CycloneDDS (headers, `idlc`) or a C compiler is missing the tests print SKIPPED with the
//! reason and pass; `scripts/test.sh` installs the packages first. Each wait gives up after 10 s.

#[allow(dead_code)]
#[path = "../src/cmd_deploy.rs"]
mod cmd_deploy;

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::{Duration, Instant};

const WAIT: Duration = Duration::from_secs(10);
const QUITS: usize = 20;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Builds `hg_peer`, or says why it cannot be built (the test then skips).
fn peer() -> Result<PathBuf, String> {
    let out = root().join("target/cyclonedds-peer");
    let r = Command::new("bash")
        .arg(root().join("scripts/build-cyclonedds-peer.sh"))
        .arg(&out)
        .output()
        .map_err(|e| format!("bash: {e}"))?;
    match r.status.code() {
        Some(0) => Ok(out.join("hg_peer")),
        Some(3) => Err(String::from_utf8_lossy(&r.stderr).trim().to_string()),
        _ => panic!(
            "building hg_peer failed:\n{}\n{}",
            String::from_utf8_lossy(&r.stdout),
            String::from_utf8_lossy(&r.stderr)
        ),
    }
}

/// CycloneDDS on the loopback interface only.
const CYCLONE_URI: &str = r#"<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface name="lo"/></Interfaces></General></Domain></CycloneDDS>"#;

/// A child process whose output lines arrive on a channel; killed when dropped.
struct Proc {
    name: &'static str,
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<String>,
    seen: Vec<String>,
}

impl Proc {
    fn spawn(name: &'static str, cmd: &mut Command) -> Proc {
        let mut child = cmd
            .env("CYCLONEDDS_URI", CYCLONE_URI)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let (tx, lines) = channel();
        let out = child.stdout.take().unwrap();
        let err = child.stderr.take().unwrap();
        for r in [
            Box::new(out) as Box<dyn std::io::Read + Send>,
            Box::new(err),
        ] {
            let tx = tx.clone();
            std::thread::spawn(move || {
                for l in BufReader::new(r).lines().map_while(Result::ok) {
                    if tx.send(l).is_err() {
                        break;
                    }
                }
            });
        }
        let stdin = child.stdin.take();
        Proc {
            name,
            child,
            stdin,
            lines,
            seen: Vec::new(),
        }
    }

    fn send(&mut self, line: &str) {
        let s = self.stdin.as_mut().expect("stdin open");
        writeln!(s, "{line}")
            .and_then(|_| s.flush())
            .unwrap_or_else(|e| panic!("{}: writing `{line}`: {e}", self.name));
    }

    /// The next output line containing `pat` (lines before it are kept in `seen`).
    fn wait_for(&mut self, pat: &str) -> String {
        self.wait_for_any(&[pat])
    }

    /// The next output line containing any of `pats`.
    fn wait_for_any(&mut self, pats: &[&str]) -> String {
        let t0 = Instant::now();
        loop {
            let left = WAIT.checked_sub(t0.elapsed()).unwrap_or_default();
            match self.lines.recv_timeout(left) {
                Ok(l) => {
                    self.seen.push(l.clone());
                    if pats.iter().any(|p| l.contains(p)) {
                        return l;
                    }
                }
                Err(_) => panic!(
                    "{}: no line with any of {pats:?} within {WAIT:?}; output so far:\n{}",
                    self.name,
                    self.seen.join("\n")
                ),
            }
        }
    }

    /// Waits for the exit (at most [`WAIT`]), then for the output to end; returns all lines.
    fn finish(mut self) -> (std::process::ExitStatus, Vec<String>) {
        drop(self.stdin.take());
        let t0 = Instant::now();
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s;
            }
            assert!(
                t0.elapsed() < WAIT,
                "{}: did not exit within {WAIT:?}:\n{}",
                self.name,
                self.seen.join("\n")
            );
            std::thread::sleep(Duration::from_millis(10));
        };
        while let Ok(l) = self.lines.recv_timeout(Duration::from_secs(2)) {
            self.seen.push(l);
        }
        (status, std::mem::take(&mut self.seen))
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `key=value` fields of a line such as `REPORT cmds=3 last=damping`.
fn field<'a>(line: &'a str, key: &str) -> &'a str {
    line.split_whitespace()
        .find_map(|w| w.strip_prefix(key).and_then(|r| r.strip_prefix('=')))
        .unwrap_or_else(|| panic!("no `{key}=` in `{line}`"))
}
fn num(line: &str, key: &str) -> f64 {
    field(line, key)
        .parse()
        .unwrap_or_else(|e| panic!("`{key}` in `{line}`: {e}"))
}

fn domain(offset: u32) -> String {
    (100 + std::process::id() % 100 + offset).to_string()
}

#[test]
fn deploy_against_a_cyclonedds_robot() {
    let peer = match peer() {
        Ok(p) => p,
        Err(why) => {
            println!("SKIPPED deploy_against_a_cyclonedds_robot: CycloneDDS unavailable: {why}");
            return;
        }
    };
    let dir = std::env::temp_dir().join(format!("haic-cyclone-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let policy = dir.join("policy.haic");
    let spec =
        haic_env::TaskSpec::builtin("default", &haic_env::spec::default_data_root()).unwrap();
    cmd_deploy::random_artifact(&spec, 1)
        .unwrap()
        .save(&policy)
        .unwrap();
    let d = domain(0);
    let mut robot = Proc::spawn("hg_peer robot", Command::new(&peer).args(["robot", &d]));
    robot.wait_for("READY");
    let t_start = Instant::now();
    let deploy = || {
        Proc::spawn(
            "haic deploy",
            Command::new(env!("CARGO_BIN_EXE_haic"))
                .args(["deploy", "--policy"])
                .arg(&policy)
                .args(["--domain", &d, "--interface", "lo", "--move-seconds", "0.2"]),
        )
    };
    // Into Hold. The FSM refuses the move while its last valid state is older than the state
    // timeout (100 ms), which is right: after the robot's silence or bad-CRC spell its states
    // resume only once it has seen Damping, and on a loaded machine the first fresh one can
    // arrive after the key. Such a refusal is retried (at most 20 times, 50 ms apart); any other
    // outcome fails.
    let to_hold = |p: &mut Proc| {
        for attempt in 0.. {
            p.send("s");
            let l = p.wait_for_any(&["mode MoveToDefault", "refused MoveToDefault"]);
            if l.contains("mode MoveToDefault") {
                break;
            }
            assert!(l.contains("no valid rt/lowstate") && attempt < 20, "{l}");
            std::thread::sleep(Duration::from_millis(50));
        }
        p.wait_for("mode Hold");
    };

    for k in 0..QUITS {
        let mut dep = deploy();
        dep.wait_for("first valid LowState (mode_machine 5)");
        to_hold(&mut dep);
        if k == 0 {
            // A refused key is told with its reason.
            dep.send("r");
            let l = dep.wait_for("deploy: refused Reset");
            assert!(l.contains("does not apply in Hold"), "{l}");
            // The stale-state rule: the robot goes quiet in Hold.
            robot.send("silence");
            let stale = num(&robot.wait_for("STALE"), "ms");
            dep.wait_for("mode Damping");
            // States with a wrong CRC count as missing.
            dep.send("r");
            dep.wait_for("mode ZeroTorque");
            to_hold(&mut dep);
            robot.send("badcrc");
            let bad = num(&robot.wait_for("BADCRC"), "ms");
            dep.wait_for("mode Damping");
            eprintln!("stale state → Damping after {stale:.1} ms; bad-CRC states → Damping after {bad:.1} ms");
            for (what, ms) in [("stale", stale), ("bad CRC", bad)] {
                assert!(
                    (100.0..250.0).contains(&ms),
                    "{what}: Damping {ms} ms after the last valid state (timeout 100 ms)"
                );
            }
            dep.send("r");
            dep.wait_for("mode ZeroTorque");
            to_hold(&mut dep);
        }
        std::thread::sleep(Duration::from_millis(100)); // holding, gains on
        if k % 2 == 0 {
            dep.send("q");
        } else {
            let st = Command::new("kill")
                .args(["-INT", &dep.child.id().to_string()])
                .status()
                .unwrap();
            assert!(st.success());
        }
        let (status, out) = dep.finish();
        assert!(
            status.success(),
            "quit {k}: haic deploy failed:\n{}",
            out.join("\n")
        );
        let stop = out
            .iter()
            .find(|l| l.contains("deploy: stop:"))
            .cloned()
            .unwrap_or_default();
        std::thread::sleep(Duration::from_millis(100));
        robot.send("report");
        let rep = robot.wait_for("REPORT");
        eprintln!(
            "quit {k:2} ({}): {rep} | {stop}",
            if k % 2 == 0 { "q" } else { "SIGINT" }
        );
        assert_eq!(
            field(&rep, "last"),
            "damping",
            "quit {k}: the robot's last command: {rep}"
        );
        assert_eq!(num(&rep, "bad_crc"), 0.0, "quit {k}: {rep}");
        assert_eq!(
            num(&rep, "bad_mm"),
            0.0,
            "quit {k}: no command without the robot's mode_machine: {rep}"
        );
        assert!(
            num(&rep, "hold") > 10.0,
            "quit {k}: held with gains on before the quit: {rep}"
        );
        assert!(
            num(&rep, "damping") >= 20.0,
            "quit {k}: a stream of Damping: {rep}"
        );
        assert!(stop.contains("Damping commands over"), "quit {k}: {stop}");
    }
    robot.send("exit");
    let _ = robot.finish();
    eprintln!("{QUITS} quits in {:.1} s", t_start.elapsed().as_secs_f64());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sim_bridge_against_a_cyclonedds_controller() {
    let peer = match peer() {
        Ok(p) => p,
        Err(why) => {
            println!(
                "SKIPPED sim_bridge_against_a_cyclonedds_controller: CycloneDDS unavailable: {why}"
            );
            return;
        }
    };
    let d = domain(1);
    let mut bridge = Proc::spawn(
        "haic sim-bridge",
        Command::new(env!("CARGO_BIN_EXE_haic")).args([
            "sim-bridge",
            "--gantry",
            "--seconds",
            "6",
            "--domain",
            &d,
            "--interface",
            "lo",
        ]),
    );
    bridge.wait_for("sim-bridge: G1");
    let ctl = Proc::spawn(
        "hg_peer controller",
        Command::new(&peer).args(["controller", &d, "4"]),
    );
    let (status, out) = ctl.finish();
    assert!(status.success(), "{}", out.join("\n"));
    let c = out
        .iter()
        .find(|l| l.starts_with("CONTROLLER"))
        .cloned()
        .unwrap_or_else(|| panic!("{}", out.join("\n")));
    let (bstatus, bout) = bridge.finish();
    assert!(bstatus.success(), "{}", bout.join("\n"));
    let summary = bout
        .iter()
        .find(|l| l.starts_with("sim-bridge:") && l.contains("commands accepted"))
        .cloned()
        .unwrap_or_default();
    eprintln!("{c}\n{summary}");
    let states = num(&c, "states");
    assert!(states > 500.0, "states received: {c}");
    assert_eq!(
        num(&c, "crc_ok"),
        states,
        "every LowState CRC-valid by the SDK's algorithm: {c}"
    );
    assert_eq!(num(&c, "mm5"), states, "mode_machine 5: {c}");
    // Every state is a new one: the bridge's tick (its simulated time in ms) strictly increases
    // over the states the controller took, and simulated time advanced while it listened.
    // The received rate (`rate_hz`) is printed, not asserted: it is a real-time figure of this
    // machine's load (and bounded by the controller's own 2 ms loop over a KEEP_LAST 1 reader);
    // a test that failed on a slow minute (224 Hz once against a 250 Hz bound) tested the VM.
    assert_eq!(
        num(&c, "tick_back"),
        0.0,
        "a state with a tick not after the previous one: {c}"
    );
    assert!(
        num(&c, "tick_span_ms") > 0.0,
        "simulated time did not advance: {c}"
    );
    // "sim-bridge: S steps (P physics), A commands accepted (B bad CRC, 0 bad mode_pr), …"
    let words: Vec<&str> = summary
        .split(|ch: char| !ch.is_ascii_digit())
        .filter(|w| !w.is_empty())
        .collect();
    let (accepted, bad_crc): (f64, f64) = (words[2].parse().unwrap(), words[3].parse().unwrap());
    let (valid, bad) = (num(&c, "sent_valid"), num(&c, "sent_bad"));
    assert!(
        accepted > 0.5 * valid && accepted <= valid,
        "bridge accepted {accepted} of {valid} valid commands: {summary}"
    );
    assert!(
        bad_crc > 0.5 * bad && bad_crc <= bad,
        "bridge rejected {bad_crc} of {bad} bad-CRC commands: {summary}"
    );
    assert!(summary.contains(" 0 MuJoCo instabilities"), "{summary}");
}
