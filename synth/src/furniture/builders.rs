//! The procedural mesh builders of the shipped catalogue ([`super::CATALOG`]): boxes and
//! frusta ([`Mesh::add_box`], [`Mesh::add_frustum`]) composed into each category's shape.
//!
//! Each builder writes a mesh of size `s = [w, d, h]` (metres; x, z, y) in the object frame:
//! footprint centred at `x = z = 0`, +Y up, front facing +Z; [`super::CatalogEntry::mesh`]
//! grounds it.

use crate::mesh::Mesh;

pub(super) fn build_chair(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    let seat_h = 0.53 * h;
    let leg = 0.08 * w.min(d);
    let (x, z) = (0.5 * w - leg, 0.5 * d - leg);
    for (sx, sz) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
        let (cx, cz) = (sx * x, sz * z);
        m.add_box([cx - leg, 0.0, cz - leg], [cx + leg, seat_h, cz + leg]);
    }
    m.add_box(
        [-0.5 * w, seat_h, -0.5 * d],
        [0.5 * w, seat_h + 0.05 * h, 0.5 * d],
    );
    m.add_box(
        [-0.5 * w, seat_h + 0.05 * h, -0.5 * d],
        [0.5 * w, h, -0.5 * d + 0.08 * d],
    );
}

pub(super) fn build_couch(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    let arm = 0.1 * w.min(1.5);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, 0.12 * h, 0.5 * d]); // plinth
    m.add_box(
        [-0.5 * w + arm, 0.12 * h, -0.5 * d + 0.25 * d],
        [0.5 * w - arm, 0.5 * h, 0.5 * d],
    ); // cushions
    m.add_box(
        [-0.5 * w, 0.12 * h, -0.5 * d],
        [0.5 * w, h, -0.5 * d + 0.25 * d],
    ); // back
    for sx in [-1.0, 1.0] {
        let x0 = sx * (0.5 * w - 0.5 * arm);
        m.add_box(
            [x0 - 0.5 * arm, 0.12 * h, -0.5 * d + 0.25 * d],
            [x0 + 0.5 * arm, 0.72 * h, 0.5 * d],
        );
    }
}

pub(super) fn build_bed(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    let frame_h = 0.3 * h;
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, frame_h, 0.5 * d]); // frame
    m.add_box(
        [-0.48 * w, frame_h, -0.45 * d],
        [0.48 * w, 0.55 * h, 0.49 * d],
    ); // mattress
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, h, -0.45 * d]); // headboard
    m.add_box(
        [-0.4 * w, 0.55 * h, -0.43 * d],
        [-0.05 * w, 0.64 * h, -0.3 * d],
    ); // pillows
    m.add_box(
        [0.05 * w, 0.55 * h, -0.43 * d],
        [0.4 * w, 0.64 * h, -0.3 * d],
    );
}

pub(super) fn build_table(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    let top = 0.045;
    let leg = 0.035;
    m.add_box([-0.5 * w, h - top, -0.5 * d], [0.5 * w, h, 0.5 * d]);
    let (x, z) = (0.5 * w - 0.06, 0.5 * d - 0.06);
    for (sx, sz) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
        m.add_box(
            [sx * x - leg, 0.0, sz * z - leg],
            [sx * x + leg, h - top, sz * z + leg],
        );
    }
}

pub(super) fn build_counter(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box(
        [-0.5 * w + 0.02, 0.0, -0.5 * d],
        [0.5 * w - 0.02, 0.1, 0.5 * d - 0.05],
    ); // toe kick
    m.add_box(
        [-0.5 * w, 0.1, -0.5 * d],
        [0.5 * w, h - 0.04, 0.5 * d - 0.02],
    ); // carcass
    m.add_box([-0.5 * w, h - 0.04, -0.5 * d], [0.5 * w, h, 0.5 * d]); // worktop
    let n = ((w / 0.6).round() as i32).max(1);
    for i in 0..n {
        let x0 = -0.5 * w + w * (i as f64 + 0.5) / n as f64;
        m.add_box(
            [x0 - 0.04, h - 0.2, 0.5 * d - 0.02],
            [x0 + 0.04, h - 0.17, 0.5 * d],
        ); // handles
    }
}

pub(super) fn build_toilet(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box(
        [-0.5 * w, 0.45 * h, -0.5 * d],
        [0.5 * w, h, -0.5 * d + 0.25 * d],
    ); // cistern
    m.add_frustum([0.0, 0.0, 0.1 * d], 0.25 * w, 0.25 * w, 0.3 * h, 12); // pedestal
    m.add_frustum([0.0, 0.3 * h, 0.1 * d], 0.45 * w, 0.5 * w, 0.22 * h, 16); // bowl
    m.add_box(
        [-0.3 * w, 0.3 * h, -0.5 * d + 0.2 * d],
        [0.3 * w, 0.52 * h, 0.05 * d],
    ); // neck
    m.add_box(
        [-0.5 * w, 0.52 * h, -0.25 * d],
        [0.5 * w, 0.55 * h, 0.5 * d],
    ); // seat
}

pub(super) fn build_tv(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.3 * w, 0.0, -0.5 * d], [0.3 * w, 0.03, 0.5 * d]); // foot
    m.add_box([-0.04 * w, 0.03, -0.1 * d], [0.04 * w, 0.15 * h, 0.1 * d]); // neck
    m.add_box([-0.5 * w, 0.12 * h, -0.15 * d], [0.5 * w, h, 0.15 * d]); // panel
}

pub(super) fn build_laptop(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, 0.08 * h, 0.5 * d]); // base
    m.add_box(
        [-0.5 * w, 0.08 * h, -0.5 * d],
        [0.5 * w, h, -0.5 * d + 0.04 * d],
    ); // screen
    m.add_box(
        [-0.42 * w, 0.08 * h, -0.3 * d],
        [0.42 * w, 0.1 * h, 0.1 * d],
    ); // keys
}

pub(super) fn build_fridge(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.02, -0.5 * d], [0.5 * w, h, 0.46 * d]); // body
    m.add_box([-0.49 * w, 0.02, 0.46 * d], [0.49 * w, 0.6 * h, 0.5 * d]); // freezer door
    m.add_box([-0.49 * w, 0.61 * h, 0.46 * d], [0.49 * w, h, 0.5 * d]); // fridge door
    m.add_box(
        [0.35 * w, 0.65 * h, 0.5 * d],
        [0.4 * w, 0.9 * h, 0.5 * d + 0.03],
    ); // handles
    m.add_box(
        [0.35 * w, 0.35 * h, 0.5 * d],
        [0.4 * w, 0.55 * h, 0.5 * d + 0.03],
    );
    m.add_box([-0.45 * w, 0.0, -0.45 * d], [0.45 * w, 0.02, 0.45 * d]); // feet
}

pub(super) fn build_oven(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, h - 0.02, 0.47 * d]);
    m.add_box(
        [-0.45 * w, 0.12 * h, 0.47 * d],
        [0.45 * w, 0.72 * h, 0.5 * d],
    ); // door
    m.add_box(
        [-0.4 * w, 0.76 * h, 0.47 * d],
        [0.4 * w, 0.8 * h, 0.5 * d + 0.02],
    ); // handle
    for (x, z) in [(-0.22, -0.2), (0.22, -0.2), (-0.22, 0.2), (0.22, 0.2)] {
        m.add_frustum([x * w, h - 0.02, z * d], 0.1 * w, 0.1 * w, 0.02, 12); // hobs
    }
    for i in 0..4 {
        let x = -0.3 * w + 0.2 * w * i as f64;
        m.add_box(
            [x - 0.02, 0.82 * h, 0.47 * d],
            [x + 0.02, 0.86 * h, 0.5 * d + 0.02],
        ); // knobs
    }
}

pub(super) fn build_microwave(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.02 * h, -0.5 * d], [0.5 * w, h, 0.48 * d]);
    m.add_box(
        [-0.48 * w, 0.08 * h, 0.48 * d],
        [0.2 * w, 0.92 * h, 0.5 * d],
    ); // door
    m.add_box([0.25 * w, 0.2 * h, 0.48 * d], [0.45 * w, 0.85 * h, 0.5 * d]); // panel
    m.add_box([-0.45 * w, 0.0, -0.45 * d], [0.45 * w, 0.02 * h, 0.45 * d]); // feet
}

pub(super) fn build_sink(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, h - 0.2, 0.5 * d]); // vanity
    m.add_box([-0.5 * w, h - 0.2, -0.5 * d], [0.5 * w, h - 0.18, 0.5 * d]); // top slab
    m.add_frustum([0.0, h - 0.18, 0.05 * d], 0.28 * w, 0.36 * w, 0.1, 20); // basin
    m.add_box([-0.02, h - 0.18, -0.45 * d], [0.02, h, -0.4 * d]); // tap
    m.add_box([-0.02, h - 0.02, -0.45 * d], [0.02, h, -0.28 * d]);
}

pub(super) fn build_plant(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    let r = 0.25 * w.min(d);
    m.add_frustum([0.0, 0.0, 0.0], 0.8 * r, r, 0.3 * h, 16); // pot
    m.add_frustum([0.0, 0.3 * h, 0.0], 0.04 * w, 0.03 * w, 0.3 * h, 8); // stem
    m.add_frustum([0.0, 0.45 * h, 0.0], 0.5 * w.min(d), 0.1 * w, 0.55 * h, 10); // foliage
    m.add_box(
        [-0.5 * w, 0.5 * h, -0.06 * d],
        [0.5 * w, 0.55 * h, 0.06 * d],
    ); // leaves
    m.add_box(
        [-0.06 * w, 0.6 * h, -0.5 * d],
        [0.06 * w, 0.65 * h, 0.5 * d],
    );
}

pub(super) fn build_suitcase(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.06 * h, -0.5 * d], [0.5 * w, 0.9 * h, 0.5 * d]);
    for sx in [-1.0, 1.0] {
        m.add_box(
            [sx * 0.4 * w - 0.03, 0.0, -0.4 * d],
            [sx * 0.4 * w + 0.03, 0.06 * h, -0.2 * d],
        ); // wheels
        m.add_box(
            [sx * 0.3 * w - 0.012, 0.9 * h, -0.42 * d],
            [sx * 0.3 * w + 0.012, h, -0.36 * d],
        ); // handle bars
    }
    m.add_box([-0.3 * w, 0.97 * h, -0.42 * d], [0.3 * w, h, -0.36 * d]);
}

pub(super) fn build_cup(m: &mut Mesh, s: [f64; 3]) {
    let (w, h) = (s[0], s[2]);
    m.add_frustum([0.0, 0.0, 0.0], 0.4 * w, 0.44 * w, h, 16);
    m.add_box(
        [0.44 * w, 0.25 * h, -0.06 * w],
        [0.5 * w, 0.75 * h, 0.06 * w],
    ); // handle
    m.add_box(
        [0.4 * w, 0.25 * h, -0.06 * w],
        [0.5 * w, 0.32 * h, 0.06 * w],
    );
    m.add_box(
        [0.4 * w, 0.68 * h, -0.06 * w],
        [0.5 * w, 0.75 * h, 0.06 * w],
    );
}

pub(super) fn build_bottle(m: &mut Mesh, s: [f64; 3]) {
    let (w, h) = (s[0], s[2]);
    m.add_frustum([0.0, 0.0, 0.0], 0.5 * w, 0.5 * w, 0.6 * h, 16);
    m.add_frustum([0.0, 0.6 * h, 0.0], 0.5 * w, 0.18 * w, 0.2 * h, 16);
    m.add_frustum([0.0, 0.8 * h, 0.0], 0.16 * w, 0.16 * w, 0.2 * h, 12);
}

pub(super) fn build_book(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, 0.12 * h, 0.5 * d]); // back cover
    m.add_box(
        [-0.48 * w, 0.12 * h, -0.49 * d],
        [0.49 * w, 0.88 * h, 0.49 * d],
    ); // pages
    m.add_box([-0.5 * w, 0.88 * h, -0.5 * d], [0.5 * w, h, 0.5 * d]); // front cover
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [-0.46 * w, h, 0.5 * d]); // spine
}

pub(super) fn build_clock(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, 0.1 * h, 0.5 * d]); // base
    let r = 0.45 * w.min(0.9 * h);
    let cy = 0.1 * h + r;
    let mut face = Mesh::default();
    face.add_frustum([0.0, 0.0, 0.0], r, r, d, 24);
    // A vertical disc facing +Z: rotate the vertical cylinder by +90° about x.
    for p in &mut face.positions {
        *p = nalgebra::Point3::new(p.x, cy - p.z, -0.5 * d + p.y);
    }
    m.append(&face);
    m.add_box(
        [-0.01 * w, cy, 0.5 * d],
        [0.01 * w, cy + 0.8 * r, 0.5 * d + 0.01],
    ); // hands
    m.add_box(
        [0.0, cy - 0.01 * w, 0.5 * d],
        [0.55 * r, cy + 0.01 * w, 0.5 * d + 0.01],
    );
}

pub(super) fn build_vase(m: &mut Mesh, s: [f64; 3]) {
    let (w, h) = (s[0], s[2]);
    m.add_frustum([0.0, 0.0, 0.0], 0.3 * w, 0.5 * w, 0.45 * h, 16);
    m.add_frustum([0.0, 0.45 * h, 0.0], 0.5 * w, 0.2 * w, 0.35 * h, 16);
    m.add_frustum([0.0, 0.8 * h, 0.0], 0.2 * w, 0.3 * w, 0.2 * h, 16);
}

pub(super) fn build_bowl(m: &mut Mesh, s: [f64; 3]) {
    let (w, h) = (s[0], s[2]);
    m.add_frustum([0.0, 0.0, 0.0], 0.22 * w, 0.35 * w, 0.15 * h, 20);
    m.add_frustum([0.0, 0.15 * h, 0.0], 0.35 * w, 0.5 * w, 0.85 * h, 20);
}

pub(super) fn build_keyboard(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, 0.6 * h, 0.5 * d]);
    for row in 0..4 {
        let z0 = -0.4 * d + row as f64 * 0.2 * d;
        m.add_box([-0.46 * w, 0.6 * h, z0], [0.3 * w, h, z0 + 0.15 * d]); // key rows
    }
    m.add_box([0.34 * w, 0.6 * h, -0.4 * d], [0.46 * w, h, 0.35 * d]); // numpad
}

pub(super) fn build_mouse(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, 0.5 * h, 0.5 * d]);
    m.add_box([-0.4 * w, 0.5 * h, -0.35 * d], [0.4 * w, h, 0.3 * d]);
    m.add_box([-0.03 * w, h, 0.05 * d], [0.03 * w, 1.0 * h, 0.25 * d]);
}

pub(super) fn build_remote(m: &mut Mesh, s: [f64; 3]) {
    let (w, d, h) = (s[0], s[1], s[2]);
    m.add_box([-0.5 * w, 0.0, -0.5 * d], [0.5 * w, 0.7 * h, 0.5 * d]);
    for i in 0..5 {
        let z0 = -0.35 * d + i as f64 * 0.14 * d;
        m.add_box([-0.3 * w, 0.7 * h, z0], [0.3 * w, h, z0 + 0.08 * d]); // buttons
    }
}

#[cfg(test)]
mod tests {
    use crate::furniture::CATALOG;

    #[test]
    fn chair_has_four_legs_seat_and_back() {
        let chair = CATALOG.iter().find(|e| e.stem == "chair").unwrap().mesh();
        // 4 legs + seat + back = 6 boxes of 12 triangles.
        assert_eq!(chair.n_triangles(), 6 * 12);
        // Below the seat, the footprint is four separate columns: the centre is empty.
        let seat_h = 0.5 * 0.86;
        let under_centre = chair
            .positions
            .iter()
            .any(|p| p.y < seat_h && p.x.abs() < 0.1 && p.z.abs() < 0.1);
        assert!(!under_centre);
    }
}
