//! `--rerun FILE.rrd` (`ardet synth`, `ablation`, `replay`, `detect`): what each command logs
//! through `ardet_rerun` (entity paths and conventions: that crate's docs), behind this
//! crate's `rerun` feature. Without it [`Recorder::create`] fails with [`NOT_BUILT`] and
//! nothing else here can run (a [`Recorder`] cannot exist).
//!
//! - `synth`: each written session below its folder name (`room_00/…`): per frame the camera,
//!   the render (with `--images`), the true upright view and its warped render, the VIO points
//!   and the ground truth of both views.
//! - `ablation`: each session of the run (with `--seeds`, the first seed's) below its name,
//!   per frame: the same session data, then the
//!   `ALL` row's pipeline output (its first size estimator; every detection, before
//!   `--min-score`): the upright camera and image, every detection with its factors, the
//!   superpoints and the object stage's boxes (on the same detections as the run, the
//!   detector run once more for the recording).
//! - `replay`: per input line the camera centre, the detections with geometry at `loc` with
//!   their factors, and the superpoints.
//! - `detect`: per photo (frame = its position on the command line) the nominal camera, the
//!   photo, the upright view and the detections.
//!
//! Images are logged as JPEG (quality 90). The recording id is `ardet_rerun::recording_id` of
//! the command line, and the file appears whole when the command succeeds, after its other
//! outputs.
#![cfg_attr(
    not(feature = "rerun"),
    allow(unused_variables, unused_imports, unused_mut, dead_code)
)]

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use ardet_core::nalgebra::Point3;
use ardet_core::{ArFrame, BBox, Category, FrameOutput, MapObservation, View};
use ardet_map::OnlineSemanticMap;
use ardet_session::{RgbImage, Session};

use crate::ablation::AblationOptions;
use crate::detection_pass::detect_session;
use crate::objects::track_session_with;
use crate::setup::AblationSetup;

/// The error of `--rerun` in a build without the `rerun` feature.
pub const NOT_BUILT: &str = "--rerun: this ardet was built without the `rerun` feature: rebuild with `cargo build --release --features rerun`";

/// An open `--rerun` recording (`ardet_rerun::RerunLog`); only exists in builds with the
/// `rerun` feature.
#[derive(Debug)]
pub struct Recorder {
    #[cfg(feature = "rerun")]
    log: ardet_rerun::RerunLog,
    #[cfg(not(feature = "rerun"))]
    never: std::convert::Infallible,
}

/// The upright image the detector saw: `image` warped through `original_from_upright` onto
/// the upright canvas.
fn upright_image(image: Option<&RgbImage>, upright: &ardet_core::UprightView) -> Option<RgbImage> {
    image.map(|img| {
        ardet_session::draw::warp(
            img,
            &upright.original_from_upright,
            upright.intrinsics.width,
            upright.intrinsics.height,
        )
    })
}

/// Images go into the recording as JPEG of this quality (raw RGB would make a 640x480
/// session's recording about 2 MB a frame).
const JPEG_QUALITY: u8 = 90;

/// `img` as a JPEG file's bytes.
fn jpeg(img: &RgbImage) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, JPEG_QUALITY)
        .encode(
            &img.data,
            img.width,
            img.height,
            image::ExtendedColorType::Rgb8,
        )
        .context("encoding an image for the recording")?;
    Ok(out)
}

/// The ground truth of `view` in the frame with index `frame`, if the session has some.
fn gt_boxes(session: &Session, view: View, frame: u64) -> Option<Vec<(BBox, Category)>> {
    let gt = match view {
        View::Original => session.gt_original.as_ref(),
        View::Upright => session.gt_upright.as_ref(),
    }?;
    let boxes = gt
        .iter()
        .find(|g| g.frame_index == frame)
        .map(|g| g.instances.iter().map(|i| (i.bbox, i.category)).collect())
        .unwrap_or_default();
    Some(boxes)
}

impl Recorder {
    /// Checks `path` and starts the recording (see `ardet_rerun::RerunLog::create`), with
    /// the recording id of `command_line`.
    pub fn create(path: &Path, command_line: &[String]) -> Result<Recorder> {
        #[cfg(feature = "rerun")]
        {
            let parts: Vec<&str> = command_line.iter().map(String::as_str).collect();
            let log = ardet_rerun::RerunLog::create(path, &ardet_rerun::recording_id(&parts))?;
            Ok(Recorder { log })
        }
        #[cfg(not(feature = "rerun"))]
        Err(anyhow::anyhow!(NOT_BUILT))
    }

    /// [`Recorder::create`] when a path is given.
    pub fn open(path: Option<&Path>, command_line: &[String]) -> Result<Option<Recorder>> {
        path.map(|p| Recorder::create(p, command_line)).transpose()
    }

    /// Puts what follows below `<name>/` (`None`: the root).
    pub fn set_session(&mut self, name: Option<&str>) -> Result<()> {
        #[cfg(feature = "rerun")]
        return Ok(self.log.set_session(name)?);
        #[cfg(not(feature = "rerun"))]
        match self.never {}
    }

    /// Frame `i` of `session`: its time, camera, image (when loaded), VIO points and the
    /// ground truth of both views (where the session has it).
    pub fn log_session_frame(&self, session: &Session, i: usize) -> Result<()> {
        #[cfg(feature = "rerun")]
        {
            let f = &session.frames[i];
            let mut frame = f.ar_frame(&session.intrinsics)?;
            frame.image = None;
            self.log.log_frame(&frame)?;
            if let Some(img) = &f.image {
                self.log_jpeg(View::Original, img)?;
            }
            for view in View::BOTH {
                if let Some(boxes) = gt_boxes(session, view, f.index) {
                    self.log.log_ground_truth(view, &boxes)?;
                }
            }
            Ok(())
        }
        #[cfg(not(feature = "rerun"))]
        match self.never {}
    }

    /// The true upright view of synthetic frame `i` (the one its `gt_upright` is labelled
    /// in) with the warped render; nothing for a frame without simulator truth.
    pub fn log_true_upright(&self, session: &Session, i: usize) -> Result<()> {
        #[cfg(feature = "rerun")]
        {
            let f = &session.frames[i];
            let Some(truth) = &f.truth else {
                return Ok(());
            };
            let up = ardet::orient::upright_view(
                &session.intrinsics,
                &f.world_from_camera,
                truth.upright_roll_rad,
                ardet::orient::Canvas::Expand,
            )?;
            self.log.log_upright(&up, None)?;
            match upright_image(f.image.as_ref(), &up) {
                Some(img) => self.log_jpeg(View::Upright, &img),
                None => Ok(()),
            }
        }
        #[cfg(not(feature = "rerun"))]
        match self.never {}
    }

    /// A pipeline's output on a frame whose original image is `image` (warped into the
    /// upright view for the recording), then the map's superpoints and the objects.
    pub fn log_pipeline(
        &self,
        output: &FrameOutput,
        image: Option<&RgbImage>,
        map: Option<&OnlineSemanticMap>,
        objects: Option<&ardet::objects::ObjectTracker>,
    ) -> Result<()> {
        #[cfg(feature = "rerun")]
        {
            self.log.log_output(output, None)?;
            let warped = output
                .upright
                .as_ref()
                .and_then(|up| upright_image(image, up));
            if let Some(img) = &warped {
                self.log_jpeg(View::Upright, img)?;
            }
            if let Some(map) = map {
                self.log.log_superpoints(map)?;
            }
            if let Some(objects) = objects {
                self.log.log_objects(objects)?;
            }
            Ok(())
        }
        #[cfg(not(feature = "rerun"))]
        match self.never {}
    }

    /// Photo `index` of `ardet detect`: its nominal camera (at the origin), the photo, and
    /// the pipeline's output (upright view and detections).
    pub fn log_photo(
        &self,
        index: u64,
        frame: &ArFrame<'_>,
        photo: &RgbImage,
        output: &FrameOutput,
    ) -> Result<()> {
        #[cfg(feature = "rerun")]
        {
            self.log.set_frame(index, None);
            self.log
                .log_camera(&frame.intrinsics, &frame.world_from_camera)?;
            self.log_jpeg(View::Original, photo)?;
            self.log_pipeline(output, Some(photo), None, None)
        }
        #[cfg(not(feature = "rerun"))]
        match self.never {}
    }

    /// Frame `frame` of `ardet replay`: the camera centre, the detections with geometry at
    /// `loc` with their factors (`p = p_scale · p_map · p_l`), and the map's superpoints.
    pub fn log_replay_frame(
        &self,
        frame: u64,
        camera: &Point3<f64>,
        observations: &[MapObservation],
        p_scale: &[f64],
        p_map: &[f64],
        map: &OnlineSemanticMap,
    ) -> Result<()> {
        #[cfg(feature = "rerun")]
        {
            self.log.set_frame(frame, None);
            self.log.log_camera_center(camera)?;
            let factors: Vec<ardet_rerun::DetectionFactors> = observations
                .iter()
                .zip(p_scale.iter().zip(p_map))
                .map(|(o, (&p_scale, &p_map))| ardet_rerun::DetectionFactors {
                    label: o.label,
                    p: p_scale * p_map * o.p_l,
                    p_l: o.p_l,
                    p_scale,
                    p_map,
                    geometry: o.geometry,
                    object: None,
                })
                .collect();
            self.log.log_detection_factors(&factors)?;
            Ok(self.log.log_superpoints(map)?)
        }
        #[cfg(not(feature = "rerun"))]
        match self.never {}
    }

    /// `img` as the JPEG image of `view`.
    fn log_jpeg(&self, view: View, img: &RgbImage) -> Result<()> {
        #[cfg(feature = "rerun")]
        return Ok(self.log.log_encoded_image(view, jpeg(img)?, "image/jpeg")?);
        #[cfg(not(feature = "rerun"))]
        match self.never {}
    }

    /// Writes the recording into place (see `ardet_rerun::RerunLog::finish`); returns its
    /// path.
    pub fn finish(self) -> Result<PathBuf> {
        #[cfg(feature = "rerun")]
        return Ok(self.log.finish()?);
        #[cfg(not(feature = "rerun"))]
        match self.never {}
    }

    /// [`Recorder::finish`] when there is a recording.
    pub fn close(recorder: Option<Recorder>) -> Result<Option<PathBuf>> {
        recorder.map(Recorder::finish).transpose()
    }
}

/// `ardet synth --rerun`: every session written under `dir` (see [`crate::session_dirs`]),
/// each below its folder name.
pub fn log_written_sessions(recorder: &mut Recorder, dir: &Path) -> Result<()> {
    for path in crate::data::session_dirs(dir)? {
        let session = Session::read(&path, true)
            .with_context(|| format!("reading session {}", path.display()))?;
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into(),
        );
        recorder.set_session(Some(&name))?;
        for i in 0..session.frames.len() {
            recorder.log_session_frame(&session, i)?;
            recorder.log_true_upright(&session, i)?;
        }
    }
    Ok(())
}

/// `ardet ablation --rerun`: the sessions of the run (its shard; with `--seeds`, the first
/// seed's), each below its name, with the `ALL` row's pipeline (and object stage) output
/// frame by frame. Sessions from `--from` are read with their images; generated ones carry
/// images only for an ONNX detector.
pub fn log_ablation(options: &AblationOptions, recorder: &mut Recorder) -> Result<()> {
    let setup = AblationSetup {
        objects: true,
        ..options.data.setup()?
    };
    let total = options.data.session_count()?;
    let range = options.shard.range(total);
    let mut config = options.data.synth_config();
    config.render.images |= options.data.from.is_some();
    let sessions = options.data.sessions_in(&config, range.clone())?;
    let names = options.data.session_names(total)?;
    for (s, session) in sessions.iter().enumerate() {
        let index = range.start + s;
        let recorded = detect_session(&setup, session, index, View::Upright)?;
        recorder.set_session(names.get(index).map(String::as_str))?;
        track_session_with(
            &setup,
            session,
            index,
            &recorded,
            false,
            |i, out, pipeline| {
                recorder.log_session_frame(session, i)?;
                recorder.log_pipeline(
                    out,
                    session.frames[i].image.as_ref(),
                    pipeline.map.as_ref(),
                    Some(&pipeline.objects),
                )
            },
        )?;
    }
    Ok(())
}
