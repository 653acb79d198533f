//! Ground-truth overlays: boxes and labels drawn on renders (original or upright view), and
//! the bilinear warp that makes the upright image from the original render.

use ardet_core::{BBox, Category};
use nalgebra::{Affine2, Point2};

use crate::error::{Result, SessionError};
use crate::gt::GtInstance;
use crate::image::RgbImage;
use crate::session::{Session, SessionFrame};
use ardet_core::View;

/// A bright colour per category (stable across runs): [`Category::colour`].
pub fn category_colour(c: Category) -> [u8; 3] {
    c.colour()
}

fn put(img: &mut RgbImage, x: i64, y: i64, c: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as u32) < img.width && (y as u32) < img.height {
        let p = 3 * (y as usize * img.width as usize + x as usize);
        img.data[p..p + 3].copy_from_slice(&c);
    }
}

/// Draws a rectangle outline `thickness` pixels wide, inside `[x0, x1) x [y0, y1)`.
pub fn draw_rect(
    img: &mut RgbImage,
    x0: i64,
    y0: i64,
    x1: i64,
    y1: i64,
    thickness: i64,
    c: [u8; 3],
) {
    for t in 0..thickness {
        for x in x0..x1 {
            put(img, x, y0 + t, c);
            put(img, x, y1 - 1 - t, c);
        }
        for y in y0..y1 {
            put(img, x0 + t, y, c);
            put(img, x1 - 1 - t, y, c);
        }
    }
}

/// Draws a straight line from `(x0, y0)` to `(x1, y1)` (pixel coordinates, clipped to the
/// image), `thickness` pixels wide (a square brush), by stepping along the longer axis.
pub fn draw_line(img: &mut RgbImage, a: [f64; 2], b: [f64; 2], thickness: i64, c: [u8; 3]) {
    let finite = a.iter().chain(&b).all(|v| v.is_finite() && v.abs() < 1e5);
    if !finite {
        return;
    }
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let steps = dx.abs().max(dy.abs()).ceil().max(1.0) as i64;
    let r = thickness / 2;
    for i in 0..=steps {
        let t = i as f64 / steps as f64;
        let (x, y) = (
            (a[0] + t * dx).floor() as i64,
            (a[1] + t * dy).floor() as i64,
        );
        for oy in -r..thickness - r {
            for ox in -r..thickness - r {
                put(img, x + ox, y + oy, c);
            }
        }
    }
}

/// 5x7 glyphs (rows, bit 4 = leftmost) for A–Z and 0–9.
const LETTERS: [[u8; 7]; 26] = [
    [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
    [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
    [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
    [0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E],
    [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
    [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
    [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
    [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
    [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
    [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
    [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
    [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
    [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
    [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
    [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
    [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
    [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
    [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
    [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
    [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
    [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
    [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
    [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
    [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
    [0x11, 0x11, 0x0A, 0x04, 0x04, 0x04, 0x04],
    [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
];
const DIGITS: [[u8; 7]; 10] = [
    [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
    [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
    [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
    [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
    [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
    [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
    [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
    [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
    [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
    [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
];

/// Draws `text` (letters, digits, spaces; others as blanks) with its top-left at `(x, y)`,
/// on a filled background; returns the label's width in pixels.
pub fn draw_label(img: &mut RgbImage, x: i64, y: i64, text: &str, fg: [u8; 3], bg: [u8; 3]) -> i64 {
    let n = text.chars().count() as i64;
    let w = 6 * n + 1;
    for yy in y..y + 9 {
        for xx in x..x + w {
            put(img, xx, yy, bg);
        }
    }
    for (i, ch) in text.chars().enumerate() {
        let glyph = match ch.to_ascii_uppercase() {
            c @ 'A'..='Z' => Some(LETTERS[(c as u8 - b'A') as usize]),
            c @ '0'..='9' => Some(DIGITS[(c as u8 - b'0') as usize]),
            _ => None,
        };
        let Some(g) = glyph else { continue };
        for (r, bits) in g.iter().enumerate() {
            for col in 0..5 {
                if bits & (0x10 >> col) != 0 {
                    put(img, x + 1 + 6 * i as i64 + col, y + 1 + r as i64, fg);
                }
            }
        }
    }
    w
}

/// Draws one box (2 px, in the category's colour) with `label` on a tab above its top-left
/// corner (inside the box when there is no room above).
pub fn draw_box(img: &mut RgbImage, bbox: &BBox, category: Category, label: &str) {
    let c = category_colour(category);
    let (x0, y0, x1, y1) = (
        bbox.x0.round() as i64,
        bbox.y0.round() as i64,
        bbox.x1.round() as i64,
        bbox.y1.round() as i64,
    );
    draw_rect(img, x0, y0, x1, y1, 2, c);
    let ly = if y0 >= 9 { y0 - 9 } else { y0 };
    draw_label(img, x0, ly, label, [0, 0, 0], c);
}

/// Draws every instance's box and its category name.
pub fn draw_instances(img: &mut RgbImage, instances: &[GtInstance]) {
    for g in instances {
        draw_box(img, &g.bbox, g.category, g.category.name());
    }
}

/// The upright image of size `width x height`: each upright pixel centre mapped through
/// `original_from_upright`, sampled bilinearly (black outside the original).
pub fn warp(
    img: &RgbImage,
    original_from_upright: &Affine2<f64>,
    width: u32,
    height: u32,
) -> RgbImage {
    let mut out = RgbImage {
        width,
        height,
        data: vec![0; 3 * width as usize * height as usize],
    };
    let (w, h) = (img.width as i64, img.height as i64);
    for y in 0..height {
        for x in 0..width {
            let p =
                original_from_upright.transform_point(&Point2::new(x as f64 + 0.5, y as f64 + 0.5));
            let (fx, fy) = (p.x - 0.5, p.y - 0.5);
            let (x0, y0) = (fx.floor() as i64, fy.floor() as i64);
            if x0 < -1 || y0 < -1 || x0 >= w || y0 >= h {
                continue;
            }
            let (ax, ay) = (fx - x0 as f64, fy - y0 as f64);
            let sample = |xx: i64, yy: i64, c: usize| -> f64 {
                let (xx, yy) = (xx.clamp(0, w - 1), yy.clamp(0, h - 1));
                img.data[3 * (yy as usize * img.width as usize + xx as usize) + c] as f64
            };
            let o = 3 * (y as usize * width as usize + x as usize);
            for c in 0..3 {
                let v = (1.0 - ay) * ((1.0 - ax) * sample(x0, y0, c) + ax * sample(x0 + 1, y0, c))
                    + ay * ((1.0 - ax) * sample(x0, y0 + 1, c) + ax * sample(x0 + 1, y0 + 1, c));
                out.data[o + c] = v.round().clamp(0.0, 255.0) as u8;
            }
        }
    }
    out
}

/// The ground truth of `view` drawn on one frame of `session`: the original render, or its
/// upright warp (the true upright view of a synthetic frame; for a recording, the view the
/// orientation stage's roll θ of its gravity gives, [`ardet_orient::roll_from_gravity`] with
/// the default tilt threshold). `None` when the frame has no ground truth in that view; an
/// error when the session has no ground truth of the view or the frame has no image.
pub fn overlay(session: &Session, frame: &SessionFrame, view: View) -> Result<Option<RgbImage>> {
    let gt = match view {
        View::Original => session.gt_original.as_ref(),
        View::Upright => session.gt_upright.as_ref(),
    };
    let gt = gt.ok_or_else(|| SessionError::Format {
        path: "gt_".to_owned().into(),
        line: 0,
        field: String::new(),
        reason: format!("no ground truth for the {view} view"),
    })?;
    let Some(img) = &frame.image else {
        return Err(SessionError::Format {
            path: "frames.jsonl".into(),
            line: 0,
            field: format!("frame {}", frame.index),
            reason: "no image (generate with --images)".into(),
        });
    };
    let Some(fgt) = gt.iter().find(|g| g.frame_index == frame.index) else {
        return Ok(None);
    };
    let mut canvas = match view {
        View::Original => img.clone(),
        View::Upright => {
            let roll = match &frame.truth {
                Some(t) => t.upright_roll_rad,
                None => {
                    let g = frame.gravity.in_camera(&frame.world_from_camera)?;
                    ardet_orient::roll_from_gravity(&g, ardet_orient::DEFAULT_MIN_TILT_DEG)
                        .unwrap_or(0.0)
                }
            };
            let pose = frame
                .truth
                .as_ref()
                .map_or(frame.world_from_camera, |t| t.world_from_camera);
            let up = ardet_orient::upright_view(
                &session.intrinsics,
                &pose,
                roll,
                ardet_orient::Canvas::Expand,
            )
            .map_err(|e| SessionError::Format {
                path: "session.json".into(),
                line: 0,
                field: "intrinsics".into(),
                reason: e.to_string(),
            })?;
            warp(
                img,
                &up.original_from_upright,
                up.intrinsics.width,
                up.intrinsics.height,
            )
        }
    };
    draw_instances(&mut canvas, &fgt.instances);
    Ok(Some(canvas))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ardet_core::BBox;

    #[test]
    fn boxes_and_labels_are_drawn_where_asked() {
        let mut img = RgbImage {
            width: 100,
            height: 60,
            data: vec![0; 3 * 100 * 60],
        };
        let chair = Category::from_name("chair").unwrap();
        let g = GtInstance {
            object_id: 0,
            category: chair,
            bbox: BBox {
                x0: 20.0,
                y0: 20.0,
                x1: 60.0,
                y1: 50.0,
            },
            area_px: 1.0,
            visible_fraction: 1.0,
            truncated: false,
            view_azimuth_rad: 0.0,
            distance_m: 1.0,
            extent_m: [1.0; 3],
        };
        draw_instances(&mut img, &[g]);
        let at = |x: usize, y: usize| &img.data[3 * (y * 100 + x)..3 * (y * 100 + x) + 3];
        assert_eq!(at(40, 49), category_colour(chair));
        assert_eq!(at(40, 35), [0, 0, 0]);
        assert_eq!(at(20, 11), category_colour(chair)); // label background above the box
    }

    #[test]
    fn identity_warp_is_lossless() {
        let img = RgbImage {
            width: 4,
            height: 3,
            data: (0..36).map(|v| v as u8 * 7).collect(),
        };
        let out = warp(&img, &Affine2::identity(), 4, 3);
        assert_eq!(out, img);
    }
}
