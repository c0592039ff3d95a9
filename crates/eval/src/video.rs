//! Video files from RGB frames: MP4 / WebM through the system's `ffmpeg` (raw RGB24 piped to its
//! stdin, libx264 / VP9), GIF through the `gif` crate. When an MP4 or WebM is asked for and no
//! `ffmpeg` runs, the video is written as a GIF next to it (same stem) and [`VideoInfo::encoder`]
//! says so.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use crate::EvalError;

/// Which encoder wrote a video.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoder {
    /// The system's `ffmpeg` (libx264 for `.mp4`, VP9 for `.webm`).
    Ffmpeg,
    /// The `gif` crate (256-colour palette per frame).
    Gif,
}

impl Encoder {
    /// `ffmpeg` / `gif`.
    pub fn as_str(self) -> &'static str {
        match self {
            Encoder::Ffmpeg => "ffmpeg",
            Encoder::Gif => "gif",
        }
    }
}

/// A finished video.
#[derive(Clone, Debug, PartialEq)]
pub struct VideoInfo {
    /// The file written (a `.gif` in place of an `.mp4` when ffmpeg was missing).
    pub path: PathBuf,
    /// The encoder used.
    pub encoder: Encoder,
    /// Frames written.
    pub frames: usize,
    /// Frame width, px.
    pub width: usize,
    /// Frame height, px.
    pub height: usize,
    /// Frames per second.
    pub fps: f64,
}

enum Sink {
    Ffmpeg {
        child: Child,
        stdin: Option<std::process::ChildStdin>,
    },
    Gif(gif::Encoder<BufWriter<File>>),
}

/// Writes RGB24 frames of one size into one video file.
pub struct VideoWriter {
    sink: Sink,
    info: VideoInfo,
}

/// The `ffmpeg` program: `$HAIC_FFMPEG` if set, else `ffmpeg` on `PATH`.
pub fn ffmpeg_program() -> PathBuf {
    std::env::var_os("HAIC_FFMPEG").map_or_else(|| PathBuf::from("ffmpeg"), PathBuf::from)
}

/// Whether [`ffmpeg_program`] runs (`ffmpeg -version` exits 0).
pub fn ffmpeg_available() -> bool {
    runs(&ffmpeg_program())
}

fn runs(program: &Path) -> bool {
    Command::new(program)
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

impl VideoWriter {
    /// A video at `path` of `width × height` frames (both even) at `fps`; the extension picks
    /// the format (`.mp4`, `.webm`, `.gif`).
    ///
    /// # Errors
    /// Odd or zero sizes, an unknown extension, a file that cannot be created, ffmpeg failing to
    /// start.
    pub fn create(path: &Path, width: usize, height: usize, fps: f64) -> Result<Self, EvalError> {
        Self::create_with(path, width, height, fps, &ffmpeg_program())
    }

    /// [`VideoWriter::create`] with the `ffmpeg` program to use.
    ///
    /// # Errors
    /// As [`VideoWriter::create`].
    pub fn create_with(
        path: &Path,
        width: usize,
        height: usize,
        fps: f64,
        ffmpeg: &Path,
    ) -> Result<Self, EvalError> {
        if width == 0
            || height == 0
            || width % 2 == 1
            || height % 2 == 1
            || width > 4096
            || height > 4096
        {
            return Err(EvalError::invalid(
                "video size",
                format!("expected even sizes in 2..=4096, found {width}×{height}"),
            ));
        }
        if !(fps.is_finite() && fps > 0.0) {
            return Err(EvalError::invalid(
                "fps",
                format!("expected > 0, found {fps}"),
            ));
        }
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let codec: &[&str] = match ext.as_str() {
            "mp4" => &[
                "-c:v",
                "libx264",
                "-pix_fmt",
                "yuv420p",
                "-crf",
                "23",
                "-movflags",
                "+faststart",
            ],
            "webm" => &[
                "-c:v",
                "libvpx-vp9",
                "-pix_fmt",
                "yuv420p",
                "-b:v",
                "0",
                "-crf",
                "35",
            ],
            "gif" => &[],
            _ => {
                return Err(EvalError::invalid(
                    "video file",
                    format!("expected .mp4, .webm or .gif, found {}", path.display()),
                ))
            }
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| EvalError::io(dir, e))?;
        }
        let info = |path: PathBuf, encoder| VideoInfo {
            path,
            encoder,
            frames: 0,
            width,
            height,
            fps,
        };
        if ext != "gif" && runs(ffmpeg) {
            let mut child = Command::new(ffmpeg)
                .args([
                    "-y",
                    "-loglevel",
                    "error",
                    "-f",
                    "rawvideo",
                    "-pix_fmt",
                    "rgb24",
                ])
                .args([
                    "-s",
                    &format!("{width}x{height}"),
                    "-r",
                    &format!("{fps}"),
                    "-i",
                    "-",
                ])
                .args(codec)
                .arg(path)
                .stdin(Stdio::piped())
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .map_err(|e| EvalError::Encoder {
                    encoder: "ffmpeg",
                    message: e.to_string(),
                })?;
            let stdin = child.stdin.take();
            return Ok(Self {
                sink: Sink::Ffmpeg { child, stdin },
                info: info(path.to_path_buf(), Encoder::Ffmpeg),
            });
        }
        let gif_path = path.with_extension("gif");
        let file = File::create(&gif_path).map_err(|e| EvalError::io(&gif_path, e))?;
        let mut enc = gif::Encoder::new(BufWriter::new(file), width as u16, height as u16, &[])
            .map_err(|e| EvalError::Encoder {
                encoder: "gif",
                message: e.to_string(),
            })?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| EvalError::Encoder {
                encoder: "gif",
                message: e.to_string(),
            })?;
        Ok(Self {
            sink: Sink::Gif(enc),
            info: info(gif_path, Encoder::Gif),
        })
    }

    /// What is being written.
    pub fn info(&self) -> &VideoInfo {
        &self.info
    }

    /// Appends one frame, RGB24 rows top to bottom (`width · height · 3` bytes).
    ///
    /// # Errors
    /// A frame of the wrong size; the encoder failing.
    pub fn push(&mut self, rgb: &[u8]) -> Result<(), EvalError> {
        let (w, h) = (self.info.width, self.info.height);
        if rgb.len() != w * h * 3 {
            return Err(EvalError::invalid(
                "video frame",
                format!(
                    "expected {w}×{h}×3 = {} bytes, found {}",
                    w * h * 3,
                    rgb.len()
                ),
            ));
        }
        match &mut self.sink {
            Sink::Ffmpeg { stdin, .. } => {
                let s = stdin.as_mut().ok_or_else(|| EvalError::Encoder {
                    encoder: "ffmpeg",
                    message: "stdin closed".into(),
                })?;
                s.write_all(rgb).map_err(|e| EvalError::Encoder {
                    encoder: "ffmpeg",
                    message: format!("writing a frame: {e}"),
                })?;
            }
            Sink::Gif(enc) => {
                let mut f = gif::Frame::from_rgb_speed(w as u16, h as u16, rgb, 10);
                f.delay = (100.0 / self.info.fps).round().max(1.0) as u16;
                enc.write_frame(&f).map_err(|e| EvalError::Encoder {
                    encoder: "gif",
                    message: e.to_string(),
                })?;
            }
        }
        self.info.frames += 1;
        Ok(())
    }

    /// Closes the file (waits for ffmpeg).
    ///
    /// # Errors
    /// ffmpeg exiting with an error (its message included); a GIF that cannot be flushed.
    pub fn finish(self) -> Result<VideoInfo, EvalError> {
        match self.sink {
            Sink::Ffmpeg { child, stdin } => {
                drop(stdin);
                let out = child.wait_with_output().map_err(|e| EvalError::Encoder {
                    encoder: "ffmpeg",
                    message: e.to_string(),
                })?;
                if !out.status.success() {
                    return Err(EvalError::Encoder {
                        encoder: "ffmpeg",
                        message: format!(
                            "{}: {}",
                            out.status,
                            String::from_utf8_lossy(&out.stderr).trim()
                        ),
                    });
                }
            }
            Sink::Gif(enc) => {
                enc.into_inner()
                    .and_then(|mut w| w.flush().map_err(Into::into))
                    .map_err(|e| EvalError::Encoder {
                        encoder: "gif",
                        message: e.to_string(),
                    })?;
            }
        }
        Ok(self.info)
    }
}

/// Decodes a GIF: (frames, width, height).
///
/// # Errors
/// A file that cannot be read or is not a GIF.
pub fn gif_frames(path: &Path) -> Result<(usize, usize, usize), EvalError> {
    let file = File::open(path).map_err(|e| EvalError::io(path, e))?;
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec =
        opts.read_info(std::io::BufReader::new(file))
            .map_err(|e| EvalError::Encoder {
                encoder: "gif",
                message: e.to_string(),
            })?;
    let (w, h) = (dec.width() as usize, dec.height() as usize);
    let mut n = 0;
    while dec
        .read_next_frame()
        .map_err(|e| EvalError::Encoder {
            encoder: "gif",
            message: e.to_string(),
        })?
        .is_some()
    {
        n += 1;
    }
    Ok((n, w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("haic_video_{}_{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn frame(w: usize, h: usize, k: usize) -> Vec<u8> {
        (0..w * h)
            .flat_map(|i| [((i + k * 7) % 251) as u8, (k * 40 % 256) as u8, 128])
            .collect()
    }

    #[test]
    fn a_gif_decodes_to_the_frames_and_size_written_and_odd_sizes_are_refused() {
        let d = tmp("gif");
        let mut v = VideoWriter::create(&d.join("a.gif"), 32, 24, 25.0).unwrap();
        for k in 0..5 {
            v.push(&frame(32, 24, k)).unwrap();
        }
        assert!(v.push(&[0; 10]).is_err());
        let info = v.finish().unwrap();
        assert_eq!((info.encoder, info.frames), (Encoder::Gif, 5));
        assert_eq!(gif_frames(&info.path).unwrap(), (5, 32, 24));
        assert!(VideoWriter::create(&d.join("b.gif"), 33, 24, 25.0).is_err());
        assert!(VideoWriter::create(&d.join("b.avi"), 32, 24, 25.0).is_err());
        std::fs::remove_dir_all(d).ok();
    }

    #[test]
    fn an_mp4_without_ffmpeg_becomes_a_gif_named_so() {
        let d = tmp("noff");
        // A program that does not exist stands for a machine without ffmpeg.
        let mut v = VideoWriter::create_with(
            &d.join("r.mp4"),
            16,
            16,
            10.0,
            Path::new("/nonexistent/ffmpeg"),
        )
        .unwrap();
        v.push(&frame(16, 16, 0)).unwrap();
        let info = v.finish().unwrap();
        assert_eq!(info.encoder, Encoder::Gif);
        assert_eq!(info.path, d.join("r.gif"));
        assert_eq!(gif_frames(&info.path).unwrap(), (1, 16, 16));
        std::fs::remove_dir_all(d).ok();
    }
}
