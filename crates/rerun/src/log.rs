//! [`RerunLog`]: one `.rrd` recording that appears whole on [`RerunLog::finish`] or not at all.

use std::cell::{Cell, RefCell};
use std::path::{Path, PathBuf};
use std::time::Duration;

use ardet_core::nalgebra::Point3;
use ardet_core::{
    ArFrame, BBox, Category, FrameOutput, FusedDetection, ImageView, Intrinsics, UprightView, View,
};
use ardet_map::OnlineSemanticMap;
use ardet_objects::ObjectTracker;
use rerun::blueprint;
use rerun::log::ChunkBatcherConfig;
use rerun::{EntityPath, EntityPathPart, RecordingStream, RecordingStreamBuilder};

use crate::archetypes::{self, DetectionFactors};
use crate::error::RerunError;
use crate::paths;

/// The application id every ardet recording carries.
pub const APPLICATION_ID: &str = "ardet";

/// Chunks are cut by size only, never by a clock: what goes into a chunk depends on the data,
/// not on timing.
const BATCHER: ChunkBatcherConfig = ChunkBatcherConfig {
    flush_tick: Duration::MAX,
    flush_num_bytes: 2 * 1024 * 1024,
    flush_num_rows: u64::MAX,
    ..ChunkBatcherConfig::DEFAULT
};

/// A recording being written to `FILE.rrd`.
///
/// Data goes to a hidden temporary file beside the target (`.FILE.rrd.<pid>.partial`);
/// [`RerunLog::finish`] flushes the SDK, writes the footer, fsyncs and renames it into
/// place. Dropping a `RerunLog` without `finish` (an error, a panic) removes the temporary
/// file: a failed command leaves no `.rrd` behind, and never a truncated one (a process
/// killed outright leaves only the hidden temporary file).
///
/// Every `log_*` call logs at the time set by [`RerunLog::set_frame`], below the session
/// root set by [`RerunLog::set_session`] (see the crate docs for the paths).
#[derive(Debug)]
pub struct RerunLog {
    rec: RecordingStream,
    target: PathBuf,
    temp: PathBuf,
    session: Option<EntityPathPart>,
    /// Whether the current session's `world` still lacks its `ViewCoordinates`.
    world_pending: Cell<bool>,
    /// Every session logged so far, in order, and whether it has a camera (a pinhole): what
    /// the blueprint shows.
    layout: RefCell<Vec<(Option<EntityPathPart>, bool)>>,
    finished: bool,
}

/// A stable recording id from a command's inputs: `ardet-` and the FNV-1a 64 hash of the
/// parts (joined by NUL), in hex. The same inputs name the same recording, so the viewer
/// replaces an older file's data instead of showing both.
pub fn recording_id(parts: &[&str]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for (i, part) in parts.iter().enumerate() {
        let separator = (i > 0).then_some(0u8);
        for b in separator.into_iter().chain(part.bytes()) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("ardet-{h:016x}")
}

/// Checks `path` before anything is written: it ends in `.rrd`, names a file (not a folder)
/// and its folder exists.
pub fn check_path(path: &Path) -> Result<(), RerunError> {
    let bad = |reason: String| RerunError::Path {
        path: path.to_path_buf(),
        reason,
    };
    if path.extension().is_none_or(|e| e != "rrd") {
        return Err(bad("must end in .rrd".into()));
    }
    if path.is_dir() {
        return Err(bad("is a folder".into()));
    }
    let folder = folder_of(path);
    if !folder.is_dir() {
        return Err(bad(format!(
            "the folder {} does not exist",
            folder.display()
        )));
    }
    Ok(())
}

fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

fn sdk<T, E: std::fmt::Display>(what: &'static str, r: Result<T, E>) -> Result<T, RerunError> {
    r.map_err(|e| RerunError::sdk(what, e))
}

impl RerunLog {
    /// Starts a recording that [`RerunLog::finish`] writes to `path` (see [`check_path`]),
    /// with the recording id `recording_id` (e.g. [`recording_id`] of the command's inputs).
    ///
    /// The recording carries no `log_time` timeline and no start time, only the `frame` and
    /// `time` timelines ardet sets; the `RERUN` environment variable cannot disable it.
    pub fn create(path: impl AsRef<Path>, recording_id: &str) -> Result<RerunLog, RerunError> {
        let path = path.as_ref();
        check_path(path)?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let temp = folder_of(path).join(format!(".{name}.{}.partial", std::process::id()));
        let rec = sdk(
            "creating the recording",
            RecordingStreamBuilder::new(APPLICATION_ID)
                .recording_id(recording_id)
                .enabled(true)
                .batcher_config(BATCHER)
                .save(&temp),
        )?;
        rec.set_log_time_enabled(false);
        rec.set_log_tick_enabled(false);
        // The viewer's name of the recording: the file's stem.
        let stem = path
            .file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        sdk("naming the recording", rec.send_recording_name(stem))?;
        let log = RerunLog {
            rec,
            target: path.to_path_buf(),
            temp,
            session: None,
            world_pending: Cell::new(true),
            layout: RefCell::new(Vec::new()),
            finished: false,
        };
        sdk(
            "logging the annotation context",
            log.rec
                .log_static(EntityPath::root(), &archetypes::coco_context()),
        )?;
        Ok(log)
    }

    /// The `.rrd` this recording is written to on [`RerunLog::finish`].
    pub fn path(&self) -> &Path {
        &self.target
    }

    /// The underlying stream, to log more than ardet does (use [`RerunLog::entity`] for paths
    /// below the current session).
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// `rel` (e.g. [`paths::CAMERA`]) below the current session's root.
    pub fn entity(&self, rel: &str) -> EntityPath {
        let mut parts: Vec<EntityPathPart> = self.session.iter().cloned().collect();
        parts.extend(
            rel.split('/')
                .filter(|p| !p.is_empty())
                .map(EntityPathPart::new),
        );
        EntityPath::new(parts)
    }

    /// Puts what follows below `<name>/` (`None`: the root again): one tree per session when
    /// a recording holds several. The name is escaped as rerun needs (any text works).
    pub fn set_session(&mut self, name: Option<&str>) -> Result<(), RerunError> {
        self.session = match name {
            Some("") => {
                return Err(RerunError::SessionName {
                    name: String::new(),
                    reason: "must not be empty",
                });
            }
            Some(n) => Some(EntityPathPart::new(n)),
            None => None,
        };
        self.world_pending.set(true);
        Ok(())
    }

    /// Logs `archetypes` at `rel`, after the world's axes when this session has none yet.
    fn log_all(
        &self,
        what: &'static str,
        rel: &str,
        archetypes: &[&dyn rerun::AsComponents],
    ) -> Result<(), RerunError> {
        if self.world_pending.replace(false) {
            self.layout.borrow_mut().push((self.session.clone(), false));
            sdk(
                "logging the world's axes",
                self.rec.log_static(
                    self.entity(paths::WORLD),
                    &rerun::ViewCoordinates::RIGHT_HAND_Y_UP(),
                ),
            )?;
        }
        let all: Vec<&dyn rerun::AsComponents> = archetypes.to_vec();
        sdk(what, self.rec.log(self.entity(rel), &all))
    }

    fn log(
        &self,
        what: &'static str,
        rel: &str,
        archetype: &impl rerun::AsComponents,
    ) -> Result<(), RerunError> {
        self.log_all(what, rel, &[archetype as &dyn rerun::AsComponents])
    }

    /// Sets the time of what follows: `frame` (sequence) and, where known, `time` (the
    /// capture time, seconds; without one the `time` timeline is left out).
    pub fn set_frame(&self, frame: u64, timestamp_s: Option<f64>) {
        self.rec
            .set_time_sequence(paths::FRAME_TIMELINE, frame.min(i64::MAX as u64) as i64);
        match timestamp_s.filter(|t| t.is_finite()) {
            Some(t) => self.rec.set_duration_secs(paths::TIME_TIMELINE, t),
            None => self.rec.disable_timeline(paths::TIME_TIMELINE),
        }
    }

    /// One AR frame: sets its time ([`RerunLog::set_frame`]), then logs the camera, the
    /// original image (when the frame has one) and the VIO points.
    pub fn log_frame(&self, frame: &ArFrame<'_>) -> Result<(), RerunError> {
        self.set_frame(frame.index, Some(frame.timestamp_s));
        self.log_camera(&frame.intrinsics, &frame.world_from_camera)?;
        if let Some(image) = &frame.image {
            self.log_image(View::Original, image)?;
        }
        self.log_points(frame.points_in_world)
    }

    /// The camera: `world_from_camera` (OpenCV: x right, y down, z forward) and `K`.
    pub fn log_camera(
        &self,
        intrinsics: &Intrinsics,
        world_from_camera: &ardet_core::nalgebra::Isometry3<f64>,
    ) -> Result<(), RerunError> {
        self.log(
            "logging the camera pose",
            paths::CAMERA,
            &archetypes::transform(world_from_camera),
        )?;
        if let Some(last) = self.layout.borrow_mut().last_mut() {
            last.1 = true;
        }
        self.log(
            "logging the camera",
            paths::CAMERA,
            &archetypes::pinhole(intrinsics),
        )
    }

    /// A camera known by its centre only (`ardet replay`): a translation at
    /// [`paths::CAMERA`], no pinhole.
    pub fn log_camera_center(&self, center: &Point3<f64>) -> Result<(), RerunError> {
        self.log(
            "logging the camera centre",
            paths::CAMERA,
            &rerun::Transform3D::from_translation([
                center.x as f32,
                center.y as f32,
                center.z as f32,
            ]),
        )
    }

    /// The image of `view`: [`paths::CAMERA_IMAGE`] or [`paths::UPRIGHT_IMAGE`].
    pub fn log_image(&self, view: View, image: &ImageView<'_>) -> Result<(), RerunError> {
        let rel = match view {
            View::Original => paths::CAMERA_IMAGE,
            View::Upright => paths::UPRIGHT_IMAGE,
        };
        self.log("logging an image", rel, &archetypes::image(image))
    }

    /// An encoded image of `view` (`EncodedImage`: the bytes of a JPEG or PNG file and its
    /// media type, e.g. `image/jpeg`), at the same paths as [`RerunLog::log_image`]: a
    /// fraction of the size of raw RGB.
    pub fn log_encoded_image(
        &self,
        view: View,
        contents: Vec<u8>,
        media_type: &str,
    ) -> Result<(), RerunError> {
        let rel = match view {
            View::Original => paths::CAMERA_IMAGE,
            View::Upright => paths::UPRIGHT_IMAGE,
        };
        let image = rerun::EncodedImage::new(contents)
            .with_media_type(rerun::components::MediaType::from(media_type.to_owned()));
        self.log("logging an encoded image", rel, &image)
    }

    /// The frame's VIO points.
    pub fn log_points(&self, points: &[Point3<f64>]) -> Result<(), RerunError> {
        self.log(
            "logging the points",
            paths::POINTS,
            &archetypes::points(points),
        )
    }

    /// The pipeline's output of one frame: [`RerunLog::log_upright`] with `upright_image`
    /// (the upright image the detector saw, when the caller has one), then
    /// [`RerunLog::log_detections`].
    pub fn log_output(
        &self,
        output: &FrameOutput,
        upright_image: Option<&ImageView<'_>>,
    ) -> Result<(), RerunError> {
        if let Some(up) = &output.upright {
            self.log_upright(up, upright_image)?;
        }
        self.log_detections(output.upright.as_ref(), &output.detections)
    }

    /// The upright virtual camera (`world_from_virtual`, `K'` and its canvas) and, when
    /// given, its image.
    pub fn log_upright(
        &self,
        upright: &UprightView,
        image: Option<&ImageView<'_>>,
    ) -> Result<(), RerunError> {
        self.log(
            "logging the upright pose",
            paths::UPRIGHT,
            &archetypes::transform(&upright.world_from_virtual),
        )?;
        self.log(
            "logging the upright camera",
            paths::UPRIGHT,
            &archetypes::pinhole(&upright.intrinsics),
        )?;
        match image {
            Some(image) => self.log_image(View::Upright, image),
            None => Ok(()),
        }
    }

    /// Every detection as a box in upright pixels with its factors
    /// ([`paths::UPRIGHT_DETECTIONS`]), the same boxes mapped back into the original image
    /// when `upright` is known ([`paths::CAMERA_DETECTIONS`]), and the detections with
    /// geometry at their `loc` ([`RerunLog::log_detection_factors`]).
    pub fn log_detections(
        &self,
        upright: Option<&UprightView>,
        detections: &[FusedDetection],
    ) -> Result<(), RerunError> {
        if let Some(up) = upright {
            let strips: Vec<Vec<[f32; 2]>> = detections
                .iter()
                .map(|d| archetypes::box_in_original(&d.bbox, &up.original_from_upright))
                .collect();
            self.log(
                "logging the detections in the original image",
                paths::CAMERA_DETECTIONS,
                &rerun::LineStrips2D::new(strips)
                    .with_class_ids(detections.iter().map(|d| d.label.coco_id() as u16))
                    .with_labels(
                        detections
                            .iter()
                            .map(|d| archetypes::detection_label(d.label, d.p)),
                    ),
            )?;
        }
        let boxes: Vec<(BBox, Category, String)> = detections
            .iter()
            .map(|d| (d.bbox, d.label, archetypes::detection_label(d.label, d.p)))
            .collect();
        let factors: Vec<DetectionFactors> =
            detections.iter().map(DetectionFactors::from).collect();
        self.log_all(
            "logging the detections",
            paths::UPRIGHT_DETECTIONS,
            &[
                &archetypes::boxes2d(&boxes) as &dyn rerun::AsComponents,
                &archetypes::factor_values(&factors),
            ],
        )?;
        self.log_detection_factors(&factors)
    }

    /// Detections with geometry as points at their `loc` ([`paths::DETECTIONS_3D`]), every
    /// factor beside each; those without geometry have no place in the world and are left
    /// out (`det` keeps each one's index in `detections`).
    pub fn log_detection_factors(&self, detections: &[DetectionFactors]) -> Result<(), RerunError> {
        let (points, values) = archetypes::located_detections(detections);
        self.log_all(
            "logging the located detections",
            paths::DETECTIONS_3D,
            &[&points as &dyn rerun::AsComponents, &values],
        )
    }

    /// Ground-truth boxes of `view` (in that view's pixels), labelled with their category.
    pub fn log_ground_truth(
        &self,
        view: View,
        boxes: &[(BBox, Category)],
    ) -> Result<(), RerunError> {
        let rel = match view {
            View::Original => paths::CAMERA_GT,
            View::Upright => paths::UPRIGHT_GT,
        };
        let labelled: Vec<(BBox, Category, String)> = boxes
            .iter()
            .map(|&(b, c)| (b, c, c.name().to_owned()))
            .collect();
        self.log(
            "logging the ground truth",
            rel,
            &archetypes::boxes2d(&labelled),
        )
    }

    /// The semantic map's superpoints ([`OnlineSemanticMap::snapshot`]), coloured by their
    /// best label.
    pub fn log_superpoints(&self, map: &OnlineSemanticMap) -> Result<(), RerunError> {
        let (points, values) = archetypes::superpoints(map);
        self.log_all(
            "logging the superpoints",
            paths::SUPERPOINTS,
            &[&points as &dyn rerun::AsComponents, &values],
        )
    }

    /// The object stage's objects ([`ObjectTracker::objects`], every state) as
    /// gravity-aligned 3D boxes.
    pub fn log_objects(&self, tracker: &ObjectTracker) -> Result<(), RerunError> {
        let (boxes, values) = archetypes::objects(tracker);
        self.log_all(
            "logging the objects",
            paths::OBJECTS,
            &[&boxes as &dyn rerun::AsComponents, &values],
        )
    }

    /// Flushes everything, writes the file's footer, fsyncs it and renames it to
    /// [`RerunLog::path`]; returns that path.
    pub fn finish(mut self) -> Result<PathBuf, RerunError> {
        sdk(
            "sending the blueprint",
            self.blueprint()
                .send(&self.rec, blueprint::BlueprintActivation::default()),
        )?;
        sdk("flushing", self.rec.flush_blocking())?;
        // Drops the file sink: its writer thread ends and writes the footer.
        self.rec.finalize_deferred_sinks();
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| RerunError::Io { path, source }
        };
        std::fs::File::open(&self.temp)
            .and_then(|f| f.sync_all())
            .map_err(io(&self.temp))?;
        std::fs::rename(&self.temp, &self.target).map_err(io(&self.target))?;
        self.finished = true;
        let folder = folder_of(&self.target);
        // The rename itself is durable once the folder is synced (not every file system
        // allows opening a folder: best effort).
        if let Ok(dir) = std::fs::File::open(folder) {
            let _ = dir.sync_all();
        }
        Ok(self.target.clone())
    }
}

impl RerunLog {
    /// The default layout: a tab per session, each with the 3D world beside the original
    /// camera's and the upright camera's 2D views (image, boxes, ground truth).
    fn blueprint(&self) -> blueprint::Blueprint {
        let layout = self.layout.borrow();
        let tabs = layout.iter().map(|(session, has_camera)| {
            let at = |rel: &str| {
                let mut parts: Vec<EntityPathPart> = session.iter().cloned().collect();
                parts.extend(rel.split('/').map(EntityPathPart::new));
                EntityPath::new(parts)
            };
            let name = session
                .as_ref()
                .map_or_else(|| "ardet".to_owned(), |s| s.unescaped_str().to_owned());
            let world = blueprint::Spatial3DView::new(format!("{name}: world"))
                .with_origin(at(paths::WORLD));
            if !has_camera {
                return blueprint::ContainerLike::from(world);
            }
            let images = blueprint::Vertical::new([
                blueprint::Spatial2DView::new(format!("{name}: camera"))
                    .with_origin(at(paths::CAMERA))
                    .into(),
                blueprint::Spatial2DView::new(format!("{name}: upright (the detector's view)"))
                    .with_origin(at(paths::UPRIGHT))
                    .into(),
            ]);
            blueprint::Horizontal::new([world.into(), images.into()]).into()
        });
        let tabs: Vec<blueprint::ContainerLike> = tabs.collect();
        blueprint::Blueprint::new(blueprint::Tabs::new(tabs))
    }
}

impl Drop for RerunLog {
    fn drop(&mut self) {
        if !self.finished {
            self.rec.finalize_deferred_sinks();
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .expect("readable")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn bad_paths_are_refused_before_anything_is_written() {
        let dir = tempfile::tempdir().expect("tempdir");
        let cases = [
            (dir.path().join("missing/out.rrd"), "does not exist"),
            (dir.path().join("out.txt"), "must end in .rrd"),
            (dir.path().join("out"), "must end in .rrd"),
        ];
        for (path, needle) in cases {
            let err = RerunLog::create(&path, "x").expect_err("refused");
            let text = err.to_string();
            assert!(text.contains(needle), "{text} lacks {needle}");
            assert!(text.contains(&path.display().to_string()), "{text}");
        }
        let folder = dir.path().join("a.rrd");
        std::fs::create_dir(&folder).expect("mkdir");
        let err = RerunLog::create(&folder, "x").expect_err("a folder");
        assert!(err.to_string().contains("is a folder"), "{err}");
        assert_eq!(names(dir.path()), ["a.rrd"]);
    }

    #[test]
    fn an_unfinished_log_leaves_nothing_and_a_finished_one_only_its_file() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("out.rrd");
        {
            let log = RerunLog::create(&path, "x").expect("created");
            log.set_frame(0, Some(0.0));
            log.log_points(&[Point3::new(0.0, 0.0, 1.0)])
                .expect("logged");
            assert_eq!(names(dir.path()).len(), 1, "only the temporary file");
        }
        assert!(names(dir.path()).is_empty(), "{:?}", names(dir.path()));
        let log = RerunLog::create(&path, "x").expect("created");
        log.log_points(&[Point3::new(0.0, 0.0, 1.0)])
            .expect("logged");
        assert_eq!(log.finish().expect("finished"), path);
        assert_eq!(names(dir.path()), ["out.rrd"]);
        assert!(std::fs::metadata(&path).expect("file").len() > 0);
    }

    #[test]
    fn recording_ids_are_stable_and_keep_parts_apart() {
        assert_eq!(recording_id(&["a", "b"]), recording_id(&["a", "b"]));
        assert_ne!(recording_id(&["a", "b"]), recording_id(&["ab"]));
        assert_ne!(recording_id(&["a", "b"]), recording_id(&["a", "c"]));
        assert_eq!(recording_id(&[]).len(), "ardet-".len() + 16);
    }

    #[test]
    fn session_names_prefix_every_path() {
        let dir = tempfile::tempdir().expect("tempdir");
        let mut log = RerunLog::create(dir.path().join("s.rrd"), "x").expect("created");
        assert_eq!(log.entity(paths::CAMERA).to_string(), "/world/camera");
        log.set_session(Some("room_00")).expect("named");
        assert_eq!(
            log.entity(paths::CAMERA).to_string(),
            "/room_00/world/camera"
        );
        assert!(log.set_session(Some("")).is_err());
        log.set_session(None).expect("root");
        assert_eq!(log.entity(paths::OBJECTS).to_string(), "/world/objects");
    }
}
