//! Which image a detection, a ground-truth file or an evaluation is in.

/// The two images of a frame: the camera's own, and the gravity-aligned virtual upright view
/// the orientation stage makes from it (paper §3.1). Detections are made, recorded, scored
/// and drawn in one of them; this is the one type that says which.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum View {
    /// The camera's original image.
    Original,
    /// The gravity-aligned virtual upright image of the orientation stage.
    Upright,
}

impl View {
    /// Both views, original first.
    pub const BOTH: [View; 2] = [View::Original, View::Upright];

    /// `"original"` or `"upright"` (the name in file formats and file names).
    pub fn as_str(self) -> &'static str {
        match self {
            View::Original => "original",
            View::Upright => "upright",
        }
    }

    /// The view a pipeline with (`true`) or without orientation correction detects in.
    pub fn of_orientation(corrected: bool) -> View {
        if corrected {
            View::Upright
        } else {
            View::Original
        }
    }
}

impl std::fmt::Display for View {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for View {
    type Err = String;

    /// `original` or `upright`.
    fn from_str(s: &str) -> Result<View, String> {
        View::BOTH
            .into_iter()
            .find(|v| v.as_str() == s)
            .ok_or_else(|| format!("expected `original` or `upright`, got {s:?}"))
    }
}
