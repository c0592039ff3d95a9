//! Rendering end to end: a short rollout of an untrained checkpoint decodes to the frames and
//! size written; the robot and the reference ghost are both visible where the pelvis projects.
//! A machine without an EGL stack skips these tests and says why.

mod common;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, Mutex};

use haic_env::{TaskSpec, VecEnv};
use haic_eval::render::{
    render_rollout, EpisodeView, FrameRenderer, Layers, RenderRequest, RenderSettings,
};
use haic_eval::video::{ffmpeg_available, gif_frames, Encoder};
use haic_eval::EvalError;

/// One GL context at a time (MuJoCo's renderer binds it to the calling thread).
static GL: Mutex<()> = Mutex::new(());

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("haic_render_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn untrained_checkpoint(dir: &Path) -> PathBuf {
    common::tiny_run("default", dir, 3)
}

fn skip(e: &EvalError) -> bool {
    if let EvalError::NoGl { .. } = e {
        eprintln!("skipped: {e}");
        return true;
    }
    false
}

/// (frames, width, height) of an MP4 by ffprobe.
fn probe(path: &Path) -> (usize, usize, usize) {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=nb_read_frames,width,height",
            "-of",
            "csv=p=0",
        ])
        .arg(path)
        .output()
        .expect("ffprobe runs where ffmpeg does");
    let s = String::from_utf8_lossy(&out.stdout);
    let v: Vec<usize> = s
        .trim()
        .split(',')
        .map(|x| x.trim().parse().unwrap())
        .collect();
    (v[2], v[0], v[1])
}

#[test]
fn a_short_rollout_decodes_to_the_frames_and_size_written_and_leaves_the_run_untouched() {
    let _gl = GL.lock().unwrap_or_else(|e| e.into_inner());
    let d = tmp("rollout");
    let ckpt = untrained_checkpoint(&d.join("run"));
    let before = std::fs::read(&ckpt).unwrap();
    let listing = |dir: &Path| {
        let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        v.sort();
        v
    };
    let run = ckpt.parent().unwrap().parent().unwrap().to_path_buf();
    let files = listing(&run);
    let mut formats = vec!["gif"];
    if ffmpeg_available() {
        formats.push("mp4");
    } else {
        eprintln!("mp4 part skipped: no ffmpeg on PATH");
    }
    for fmt in formats {
        let req = RenderRequest {
            checkpoint: ckpt.clone(),
            task: None,
            data_root: haic_env::spec::default_data_root(),
            physics: haic_learn::Physics::Nominal,
            perturbation: None,
            seconds: 0.4,
            fps: 25.0,
            out: d.join(format!("rollout.{fmt}")),
            seed: 0,
            settings: RenderSettings {
                width: 160,
                height: 120,
                ..Default::default()
            },
        };
        let s = match render_rollout(&req) {
            Err(e) if skip(&e) => return,
            r => r.unwrap(),
        };
        // A frame at the reset and every 2nd control step; an ending step is not drawn.
        let drawn = if s.ended.is_some() {
            s.steps - 1
        } else {
            s.steps
        };
        assert_eq!(s.video.frames, 1 + drawn / 2, "{s:?}");
        assert!(s.video.frames >= 2, "{s:?}");
        let (n, w, h) = match s.video.encoder {
            Encoder::Gif => gif_frames(&s.video.path).unwrap(),
            Encoder::Ffmpeg => probe(&s.video.path),
        };
        assert_eq!((n, w, h), (s.video.frames, 160, 120), "{fmt}: {s:?}");
        assert_eq!(s.video.path, req.out);
        eprintln!(
            "{fmt}: {} frames, {:.1} ms per frame, encoder {}",
            n,
            s.render_ms_per_frame,
            s.video.encoder.as_str()
        );
    }
    // A perturbation shows: the first frame with a box 1.6 × its size differs from the nominal
    // one, and the nominal first frame is the same in a second render (deterministic).
    let first = |scale: Option<f64>, name: &str| {
        let req = RenderRequest {
            checkpoint: ckpt.clone(),
            task: None,
            data_root: haic_env::spec::default_data_root(),
            physics: haic_learn::Physics::Nominal,
            perturbation: scale.map(|v| (haic_eval::robustness::Axis::ObjectScale, v)),
            seconds: 0.04,
            fps: 25.0,
            out: d.join(name),
            seed: 0,
            settings: RenderSettings {
                width: 96,
                height: 72,
                ..Default::default()
            },
        };
        let s = render_rollout(&req).unwrap();
        first_gif_frame(&s.video.path)
    };
    let (a, b, big) = (
        first(None, "a.gif"),
        first(None, "b.gif"),
        first(Some(1.6), "big.gif"),
    );
    assert_eq!(a, b);
    let changed = a
        .chunks(4)
        .zip(big.chunks(4))
        .filter(|(x, y)| x != y)
        .count();
    assert!(changed > 50, "{changed} pixels changed by the bigger box");
    // Rendering reads the checkpoint and writes nothing into the run.
    assert_eq!(std::fs::read(&ckpt).unwrap(), before);
    assert_eq!(listing(&run), files);
    std::fs::remove_dir_all(d).ok();
}

/// The first frame of a GIF, RGBA.
fn first_gif_frame(path: &Path) -> Vec<u8> {
    let mut o = gif::DecodeOptions::new();
    o.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = o.read_info(std::fs::File::open(path).unwrap()).unwrap();
    dec.read_next_frame().unwrap().unwrap().buffer.to_vec()
}

/// Pixels of a `2r+1` square around `(col, row)` whose RGB differs from `base` by more than 40.
fn differing(a: &[u8], base: &[u8], w: usize, h: usize, (c, r): (f64, f64), rad: i64) -> usize {
    let mut n = 0;
    for y in (r as i64 - rad)..=(r as i64 + rad) {
        for x in (c as i64 - rad)..=(c as i64 + rad) {
            if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                continue;
            }
            let i = 3 * (y as usize * w + x as usize);
            let d: i32 = (0..3)
                .map(|k| (a[i + k] as i32 - base[i + k] as i32).abs())
                .sum();
            n += usize::from(d > 40);
        }
    }
    n
}

#[test]
fn the_robot_and_the_ghost_are_both_drawn_where_the_pelvis_projects() {
    let _gl = GL.lock().unwrap_or_else(|e| e.into_inner());
    let mut spec = TaskSpec::builtin("default", &haic_env::spec::default_data_root()).unwrap();
    spec.cfg.make_nominal();
    let mut venv = VecEnv::new(Arc::new(spec), 1, 0, 1).unwrap();
    venv.reset_all(Some(0));
    let (w, h) = (160, 120);
    let settings = RenderSettings {
        width: w,
        height: h,
        ..Default::default()
    };
    let mut fr = match FrameRenderer::new(&venv.envs()[0], settings.clone()) {
        Err(e) if skip(&e) => return,
        r => r.unwrap(),
    };
    let env = &venv.envs()[0];
    let mut view = EpisodeView::new(env, &settings);
    let mut shot = |l: Layers| fr.render(&mut view, env, l).unwrap().to_vec();
    let empty = shot(Layers {
        robot: false,
        ghost: false,
    });
    let robot = shot(Layers {
        robot: true,
        ghost: false,
    });
    let ghost = shot(Layers {
        robot: false,
        ghost: true,
    });
    let both = shot(Layers::ALL);
    let pelvis = {
        let d = env.mj_data();
        let p = d.xpos()[env.spec().scene.scene.robot.pelvis];
        [p[0], p[1], p[2]]
    };
    let px = fr
        .project(pelvis)
        .expect("the pelvis is in front of the camera");
    assert!(
        px.0 > 0.0 && px.0 < w as f64 && px.1 > 0.0 && px.1 < h as f64,
        "{px:?}"
    );
    let win = 10;
    let area = (2 * win + 1) * (2 * win + 1);
    let r = differing(&robot, &empty, w, h, px, win as i64);
    let g = differing(&ghost, &empty, w, h, px, win as i64);
    assert!(r > area / 8, "robot pixels at the pelvis: {r} of {area}");
    assert!(g > area / 8, "ghost pixels at the pelvis: {g} of {area}");
    // The ghost is translucent green: where it covers the pelvis, green leads red.
    let i = 3 * (px.1 as usize * w + px.0 as usize);
    assert!(
        ghost[i + 1] > ghost[i],
        "ghost pixel {:?}",
        &ghost[i..i + 3]
    );
    // Far from the robot (a corner) the empty scene, robot and ghost agree.
    assert_eq!(differing(&both, &empty, w, h, (3.0, 3.0), 3), 0);
    assert_ne!(robot, both, "the ghost changes the full frame");
}
