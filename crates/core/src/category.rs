//! The 80 COCO detection categories with their official ids (1..=90, with gaps) and names.
//!
//! Detectors that emit contiguous class indices `0..80` map them to a [`Category`] with
//! [`Category::from_index`]; COCO JSON uses [`Category::coco_id`].

use crate::error::{Error, Result};

/// `(official COCO id, name)` for the 80 detection categories, in contiguous-index order.
const COCO: [(u16, &str); 80] = [
    (1, "person"),
    (2, "bicycle"),
    (3, "car"),
    (4, "motorcycle"),
    (5, "airplane"),
    (6, "bus"),
    (7, "train"),
    (8, "truck"),
    (9, "boat"),
    (10, "traffic light"),
    (11, "fire hydrant"),
    (13, "stop sign"),
    (14, "parking meter"),
    (15, "bench"),
    (16, "bird"),
    (17, "cat"),
    (18, "dog"),
    (19, "horse"),
    (20, "sheep"),
    (21, "cow"),
    (22, "elephant"),
    (23, "bear"),
    (24, "zebra"),
    (25, "giraffe"),
    (27, "backpack"),
    (28, "umbrella"),
    (31, "handbag"),
    (32, "tie"),
    (33, "suitcase"),
    (34, "frisbee"),
    (35, "skis"),
    (36, "snowboard"),
    (37, "sports ball"),
    (38, "kite"),
    (39, "baseball bat"),
    (40, "baseball glove"),
    (41, "skateboard"),
    (42, "surfboard"),
    (43, "tennis racket"),
    (44, "bottle"),
    (46, "wine glass"),
    (47, "cup"),
    (48, "fork"),
    (49, "knife"),
    (50, "spoon"),
    (51, "bowl"),
    (52, "banana"),
    (53, "apple"),
    (54, "sandwich"),
    (55, "orange"),
    (56, "broccoli"),
    (57, "carrot"),
    (58, "hot dog"),
    (59, "pizza"),
    (60, "donut"),
    (61, "cake"),
    (62, "chair"),
    (63, "couch"),
    (64, "potted plant"),
    (65, "bed"),
    (67, "dining table"),
    (70, "toilet"),
    (72, "tv"),
    (73, "laptop"),
    (74, "mouse"),
    (75, "remote"),
    (76, "keyboard"),
    (77, "cell phone"),
    (78, "microwave"),
    (79, "oven"),
    (80, "toaster"),
    (81, "sink"),
    (82, "refrigerator"),
    (84, "book"),
    (85, "clock"),
    (86, "vase"),
    (87, "scissors"),
    (88, "teddy bear"),
    (89, "hair drier"),
    (90, "toothbrush"),
];

/// Contiguous index by COCO id (`u8::MAX` where the id is not a detection category).
const INDEX_BY_ID: [u8; 91] = {
    let mut table = [u8::MAX; 91];
    let mut i = 0;
    while i < COCO.len() {
        table[COCO[i].0 as usize] = i as u8;
        i += 1;
    }
    table
};

/// One of the 80 COCO detection categories. Cheap to copy; always valid.
///
/// ```
/// use ardet_core::Category;
/// let chair = Category::from_name("chair")?;
/// assert_eq!(chair.coco_id(), 62);
/// assert_eq!(chair.index(), 56);
/// assert_eq!(Category::from_index(56), Some(chair));
/// # Ok::<(), ardet_core::Error>(())
/// ```
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Category(u8);

impl Category {
    /// Number of COCO detection categories.
    pub const COUNT: usize = 80;

    /// The category at contiguous index `0..80` (the order most detectors emit).
    pub fn from_index(index: usize) -> Option<Self> {
        (index < Self::COUNT).then_some(Category(index as u8))
    }

    /// The category with this official COCO id (1..=90 with gaps).
    pub fn from_coco_id(id: u32) -> Option<Self> {
        let index = *INDEX_BY_ID.get(usize::try_from(id).ok()?)?;
        (index != u8::MAX).then_some(Category(index))
    }

    /// The category with this COCO name (exact, e.g. `"dining table"`).
    pub fn from_name(name: &str) -> Result<Self> {
        COCO.iter()
            .position(|(_, n)| *n == name)
            .map(|i| Category(i as u8))
            .ok_or_else(|| Error::UnknownCategory {
                what: format!("name {name:?}"),
            })
    }

    /// Like [`Category::from_coco_id`], with an error naming the id.
    pub fn try_from_coco_id(id: u32) -> Result<Self> {
        Self::from_coco_id(id).ok_or_else(|| Error::UnknownCategory {
            what: format!("id {id}"),
        })
    }

    /// Contiguous index `0..80`.
    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// Official COCO id.
    pub fn coco_id(self) -> u32 {
        COCO[self.0 as usize].0 as u32
    }

    /// COCO name.
    pub fn name(self) -> &'static str {
        COCO[self.0 as usize].1
    }

    /// A bright display colour (RGB), stable across runs and builds: one channel 255, the
    /// others in 128–255, from a hash of the COCO id. Every picture ardet draws (PNG overlays,
    /// plots, the rerun viewer) uses it, so a category looks the same everywhere.
    pub fn colour(self) -> [u8; 3] {
        let h = crate::hash::mix64(self.coco_id() as u64 * 0x9E37_79B9);
        let pick = |s: u32| 80 + ((h >> s) & 0x7F) as u8 + 48;
        let mut rgb = [pick(0), pick(8), pick(16)];
        rgb[(h % 3) as usize] = 255;
        rgb
    }

    /// All 80 categories in contiguous-index order.
    pub fn all() -> impl ExactSizeIterator<Item = Category> + Clone {
        (0..Self::COUNT as u8).map(Category)
    }
}

impl std::fmt::Debug for Category {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Category({} {:?})", self.coco_id(), self.name())
    }
}

impl std::fmt::Display for Category {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Category {
    type Err = Error;
    /// Parses a COCO name, or an official COCO id written as a number.
    fn from_str(s: &str) -> Result<Self> {
        match s.parse::<u32>() {
            Ok(id) => Self::try_from_coco_id(id),
            Err(_) => Self::from_name(s),
        }
    }
}

#[cfg(feature = "serde")]
impl serde::Serialize for Category {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u32(self.coco_id())
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for Category {
    /// Accepts an official COCO id (`62`) or a name (`"chair"`).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(serde::Deserialize)]
        #[serde(untagged)]
        enum IdOrName {
            Id(u32),
            Name(String),
        }
        match IdOrName::deserialize(d)? {
            IdOrName::Id(id) => Category::try_from_coco_id(id).map_err(serde::de::Error::custom),
            IdOrName::Name(name) => Category::from_name(&name).map_err(serde::de::Error::custom),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_are_bright_and_stable() {
        for c in Category::all() {
            let rgb = c.colour();
            assert!(rgb.contains(&255), "{c}: {rgb:?}");
            assert!(rgb.iter().all(|&v| v >= 128), "{c}: {rgb:?}");
        }
        // Pinned: the PNG overlays and the rerun viewer draw chairs in this colour.
        let chair = Category::from_name("chair").map(Category::colour).ok();
        assert_eq!(chair, Some([236, 255, 197]));
    }

    #[test]
    fn table_has_80_distinct_increasing_ids() {
        assert_eq!(COCO.len(), 80);
        assert!(COCO.windows(2).all(|w| w[0].0 < w[1].0));
        assert_eq!(COCO[0], (1, "person"));
        assert_eq!(COCO[79], (90, "toothbrush"));
    }

    #[test]
    fn known_ids_round_trip() {
        for (id, name, index) in [
            (62, "chair", 56),
            (67, "dining table", 60),
            (1, "person", 0),
            (72, "tv", 62),
        ] {
            let c = Category::from_coco_id(id).unwrap();
            assert_eq!((c.name(), c.index()), (name, index));
            assert_eq!(Category::from_name(name).unwrap(), c);
            assert_eq!(Category::from_index(index).unwrap(), c);
        }
    }

    #[test]
    fn gaps_and_out_of_range_are_none() {
        for id in [
            0,
            12,
            26,
            29,
            30,
            45,
            66,
            68,
            69,
            71,
            83,
            91,
            1000,
            u32::MAX,
        ] {
            assert_eq!(Category::from_coco_id(id), None, "id {id}");
        }
        assert_eq!(Category::from_index(80), None);
        assert!(Category::from_name("sofa").is_err());
    }

    #[test]
    fn parse_accepts_names_and_ids() {
        assert_eq!("62".parse::<Category>().unwrap().name(), "chair");
        assert_eq!("potted plant".parse::<Category>().unwrap().coco_id(), 64);
        assert!("12".parse::<Category>().is_err());
    }
}
