//! The UV layout drawn over the texture panel's image: every triangle in the colour of its
//! orientation and range, UV seams, the picked triangle and its island, and the tiles of a
//! normal map that read green-down.
//!
//! A large layout is rasterised once into an image (tens of thousands of triangles are too
//! many to tessellate as egui lines every frame): edges with a DDA, one pixel wide, seams
//! two pixels wide on top. Zoomed in, the visible triangles are drawn as vectors instead.

use eframe::egui;
use glam::Vec2;
use tbn_core::diagnostics::PrimitiveDiagnostics;
use tbn_core::mesh::NEXT_CORNER;
use tbn_core::normal_map_convention::{GreenGuess, NormalMapHints, TILE};
use tbn_core::{Material, Primitive, Scene, UvConvention};

use super::picking::Pick;

/// An RGBA colour, unpremultiplied.
pub(crate) type Rgba = [u8; 4];

/// The colour of a triangle by its UV orientation and range (see the panel's legend).
pub(crate) fn triangle_colour(uv: [Vec2; 3], convention: UvConvention) -> Rgba {
    let v_up = uv.map(|x| convention.to_v_up(x));
    let area = (v_up[1] - v_up[0]).perp_dot(v_up[2] - v_up[0]);
    let outside = uv
        .iter()
        .any(|p| p.x < 0.0 || p.x > 1.0 || p.y < 0.0 || p.y > 1.0);
    if area == 0.0 {
        [255, 220, 0, 255]
    } else if outside {
        [255, 140, 0, 255]
    } else if area < 0.0 {
        [255, 60, 60, 255]
    } else {
        [200, 200, 200, 150]
    }
}

/// The seam colour.
pub(crate) const SEAM: Rgba = [40, 255, 120, 255];

/// UV to image position (0..1, y down): the rule the renderer samples by,
/// [`UvConvention::to_v_down`] (x = u, y = v for glTF, y = 1 − v for OBJ).
pub(crate) fn to_image(uv: Vec2, convention: UvConvention) -> Vec2 {
    convention.to_v_down(uv)
}

/// Rasterises the UV layout of `prim` (UV set `uv_set`) into a `w` × `h` RGBA image
/// (transparent where no edge is), seams from `seams` on top. Triangles with indices or UVs
/// out of range are skipped.
pub(crate) fn rasterize(
    prim: &Primitive,
    uv_set: usize,
    seams: &[(u32, u8)],
    w: usize,
    h: usize,
) -> Vec<u8> {
    let mut out = vec![0u8; w * h * 4];
    let Some(uvs) = prim.uvs(uv_set) else {
        return out;
    };
    let convention = prim.uv_convention;
    let tri = |t: usize| -> Option<[Vec2; 3]> {
        let i = prim.indices.get(3 * t..3 * t + 3)?;
        Some([
            *uvs.get(i[0] as usize)?,
            *uvs.get(i[1] as usize)?,
            *uvs.get(i[2] as usize)?,
        ])
    };
    let size = Vec2::new(w as f32, h as f32);
    let mut plot = |x: i64, y: i64, c: Rgba| {
        if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
            return;
        }
        let k = 4 * (y as usize * w + x as usize);
        // "Over" with the edge's alpha; coverage accumulates where edges cross.
        let a = f32::from(c[3]) / 255.0;
        for ch in 0..3 {
            let d = f32::from(out[k + ch]);
            out[k + ch] = (f32::from(c[ch]) * a + d * (1.0 - a)).round() as u8;
        }
        out[k + 3] = out[k + 3].max(c[3]);
    };
    let mut line = |a: Vec2, b: Vec2, c: Rgba, width: i64| {
        let (a, b) = (a * size, b * size);
        // Only the part inside the image is stepped along: UVs far outside [0, 1] (tiling,
        // or garbage) cost no more than a line across the image.
        let Some((a, b)) = clip(a, b, size) else {
            return;
        };
        let steps = (b - a).abs().max_element().ceil().max(1.0) as i64;
        for s in 0..=steps {
            let p = a + (b - a) * (s as f32 / steps as f32);
            // u or v = 1 is the last pixel, not one past it.
            let edge = |c: f32, n: f32| if c == n { n - 1.0 } else { c.floor() };
            let (x, y) = (edge(p.x, size.x) as i64, edge(p.y, size.y) as i64);
            for dy in 0..width {
                for dx in 0..width {
                    plot(x + dx, y + dy, c);
                }
            }
        }
    };
    for t in 0..prim.indices.len() / 3 {
        let Some(uv) = tri(t) else { continue };
        let c = triangle_colour(uv, convention);
        let p = uv.map(|x| to_image(x, convention));
        for k in 0..3 {
            line(p[k], p[NEXT_CORNER[k]], c, 1);
        }
    }
    for &(t, k) in seams {
        let Some(uv) = tri(t as usize) else { continue };
        let (a, b) = (uv[k as usize], uv[NEXT_CORNER[k as usize]]);
        line(to_image(a, convention), to_image(b, convention), SEAM, 2);
    }
    out
}

/// Liang–Barsky: the part of segment a–b inside [0, size.x] × [0, size.y], if any; `None`
/// for non-finite ends too.
fn clip(a: Vec2, b: Vec2, size: Vec2) -> Option<(Vec2, Vec2)> {
    if !(a.is_finite() && b.is_finite()) {
        return None;
    }
    let d = b - a;
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for (p, q) in [
        (-d.x, a.x),
        (d.x, size.x - a.x),
        (-d.y, a.y),
        (d.y, size.y - a.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then(|| (a + d * t0, a + d * t1))
}

/// What the panel's legend says of the colours.
pub(crate) const LEGEND: &str = "UVs: grey = normal, red = mirrored (w = −1), yellow = zero area, \
     orange = outside [0, 1], green = UV seam, cyan = picked triangle and its island, \
     magenta = tiles that read green-down.";

/// Above this many triangles the zoomed-out layout is rasterised once ([`raster`]).
const VECTOR_TRIANGLES: usize = 20_000;
/// Zoomed in to at least this many points per texel, the visible triangles are drawn as
/// lines again (few are visible then).
const VECTOR_TEXEL_POINTS: f32 = 3.0;
/// At most this many triangles of the picked island are filled.
const MAX_FILLED: usize = 20_000;
/// The side of the rasterised layout, pixels.
const RASTER_SIDE: usize = 2048;

const PICK: egui::Color32 = egui::Color32::from_rgb(0, 230, 255);
const TILE_DOWN: egui::Color32 = egui::Color32::from_rgb(255, 0, 255);

/// Which layout a rasterised overlay shows (the panel keeps one per scene).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct OverlayKey {
    pub(crate) mesh: usize,
    pub(crate) slot: usize,
    /// The normal map's UV set, or the base colour's.
    pub(crate) normal: bool,
}

/// The UV set the material's normal (or base colour) texture samples with; 0 without one.
fn slot_uv_set(material: Option<&Material>, normal: bool) -> usize {
    material
        .and_then(|m| {
            if normal {
                m.normal_texture.map(|n| n.texture.uv_set())
            } else {
                m.base_color_texture.map(|t| t.uv_set())
            }
        })
        .unwrap_or(0) as usize
}

/// The rasterised layout of `prim` when it has more than [`VECTOR_TRIANGLES`] triangles.
pub(crate) fn raster(
    ctx: &egui::Context,
    scene: &Scene,
    prim: &Primitive,
    diagnostics: Option<&PrimitiveDiagnostics>,
    normal: bool,
) -> Option<egui::TextureHandle> {
    if prim.indices.len() / 3 <= VECTOR_TRIANGLES {
        return None;
    }
    let uv_set = slot_uv_set(scene.material_of(prim), normal);
    let seams = diagnostics
        .map(|d| d.seam_edges.as_slice())
        .unwrap_or_default();
    let pixels = rasterize(prim, uv_set, seams, RASTER_SIDE, RASTER_SIDE);
    let image = egui::ColorImage::from_rgba_unmultiplied([RASTER_SIDE, RASTER_SIDE], &pixels);
    Some(ctx.load_texture("uv overlay", image, egui::TextureOptions::LINEAR))
}

/// What [`paint`] draws.
pub(crate) struct Layout<'a> {
    pub(crate) primitive: &'a Primitive,
    pub(crate) material: Option<&'a Material>,
    pub(crate) diagnostics: Option<&'a PrimitiveDiagnostics>,
    /// The picked vertex, when it is on this primitive.
    pub(crate) pick: Option<&'a Pick>,
    /// Over the normal map (else the base colour).
    pub(crate) normal: bool,
    /// The normal map's convention hints, for the green-down tiles.
    pub(crate) hints: Option<&'a NormalMapHints>,
    /// The rasterised layout of a large primitive.
    pub(crate) overlay: Option<&'a egui::TextureHandle>,
    /// The seam doctor's edges, coloured by their jump (both sides), drawn on top.
    pub(crate) seams: &'a [super::seams_panel::UvSegment],
}

fn colour(c: Rgba) -> egui::Color32 {
    egui::Color32::from_rgba_unmultiplied(c[0], c[1], c[2], c[3])
}

/// Draws the layout over the image shown in `rect` (clipped to `viewport`), `texel` points
/// per texel.
pub(crate) fn paint(
    painter: &egui::Painter,
    viewport: egui::Rect,
    rect: egui::Rect,
    texel: f32,
    layout: &Layout<'_>,
) {
    if let Some(hints) = layout.hints {
        // Tiles that read green-down, outlined.
        for t in hints.tiles.iter().filter(|t| t.green == GreenGuess::Down) {
            let min = rect.min + egui::vec2(t.x as f32, t.y as f32) * texel;
            let r = egui::Rect::from_min_size(min, egui::Vec2::splat(TILE as f32 * texel))
                .intersect(rect);
            painter.rect_stroke(
                r,
                0.0,
                egui::Stroke::new(1.0, TILE_DOWN),
                egui::StrokeKind::Inside,
            );
        }
    }
    let prim = layout.primitive;
    let Some(uvs) = prim.uvs(slot_uv_set(layout.material, layout.normal)) else {
        return;
    };
    let convention = prim.uv_convention;
    let tris = Triangles {
        prim,
        uvs,
        convention,
        rect,
        visible: viewport.intersect(rect),
    };
    match layout.overlay {
        // Zoomed out on a large layout: the rasterised overlay.
        Some(handle) if texel < VECTOR_TEXEL_POINTS => {
            painter.image(
                handle.id(),
                rect,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                egui::Color32::WHITE,
            );
        }
        // Otherwise the visible triangles as lines, seams over them.
        _ => {
            tris.lines(painter);
            if let Some(d) = layout.diagnostics {
                tris.seams(painter, &d.seam_edges);
            }
        }
    }
    for &(a, b, c, width) in layout.seams {
        let (a, b) = (tris.screen(a), tris.screen(b));
        if egui::Rect::from_two_pos(a, b).intersects(tris.visible) {
            painter.line_segment([a, b], egui::Stroke::new(width, c));
        }
    }
    if let Some(pick) = layout.pick {
        tris.picked(painter, pick, layout.diagnostics);
    }
}

/// A primitive's triangles in one UV set, placed on the screen.
struct Triangles<'a> {
    prim: &'a Primitive,
    uvs: &'a [Vec2],
    convention: UvConvention,
    /// Where the image is.
    rect: egui::Rect,
    /// The part of it that shows.
    visible: egui::Rect,
}

impl Triangles<'_> {
    /// Image space as the renderer samples it, on the screen.
    fn screen(&self, uv: Vec2) -> egui::Pos2 {
        let p = to_image(uv, self.convention);
        self.rect.min + egui::vec2(p.x * self.rect.width(), p.y * self.rect.height())
    }

    fn uv(&self, t: usize) -> Option<[Vec2; 3]> {
        let i = self.prim.indices.get(3 * t..3 * t + 3)?;
        let get = |k: usize| self.uvs.get(i[k] as usize).copied();
        Some([get(0)?, get(1)?, get(2)?])
    }

    fn lines(&self, painter: &egui::Painter) {
        for t in 0..self.prim.indices.len() / 3 {
            let Some(uv) = self.uv(t) else { continue };
            let p = uv.map(|x| self.screen(x));
            if !egui::Rect::from_points(&p).intersects(self.visible) {
                continue;
            }
            let c = colour(triangle_colour(uv, self.convention));
            painter.add(egui::Shape::closed_line(
                p.to_vec(),
                egui::Stroke::new(1.0, c),
            ));
        }
    }

    /// UV seams, both sides.
    fn seams(&self, painter: &egui::Painter, seam_edges: &[(u32, u8)]) {
        for &(t, k) in seam_edges {
            let Some(uv) = self.uv(t as usize) else {
                continue;
            };
            let (a, b) = (
                self.screen(uv[k as usize]),
                self.screen(uv[NEXT_CORNER[k as usize]]),
            );
            if egui::Rect::from_two_pos(a, b).intersects(self.visible) {
                painter.line_segment([a, b], egui::Stroke::new(2.0, colour(SEAM)));
            }
        }
    }

    /// The picked triangle, its vertex, and its island filled.
    fn picked(&self, painter: &egui::Painter, pick: &Pick, d: Option<&PrimitiveDiagnostics>) {
        if let Some(d) = d
            && let Some(&island) = d.triangle_island.get(pick.triangle)
        {
            let fill = egui::Color32::from_rgba_unmultiplied(0, 230, 255, 40);
            let members = d.triangle_island.iter().enumerate();
            for (t, _) in members.filter(|&(_, &i)| i == island).take(MAX_FILLED) {
                if let Some(uv) = self.uv(t) {
                    painter.add(egui::Shape::convex_polygon(
                        uv.map(|x| self.screen(x)).to_vec(),
                        fill,
                        egui::Stroke::NONE,
                    ));
                }
            }
        }
        if let Some(uv) = self.uv(pick.triangle) {
            let p = uv.map(|x| self.screen(x));
            for k in 0..3 {
                painter.line_segment([p[k], p[NEXT_CORNER[k]]], egui::Stroke::new(2.5, PICK));
            }
        }
        if let Some(uv) = self.uvs.get(pick.vertex as usize) {
            painter.circle_filled(self.screen(*uv), 4.0, PICK);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn quad(uvs: Vec<Vec2>, convention: UvConvention) -> Primitive {
        Primitive {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::ONE, Vec3::Y],
            normals: vec![Vec3::Z; 4],
            uv_sets: vec![uvs],
            indices: vec![0, 1, 2, 0, 2, 3],
            ..tbn_core::Primitive::empty(convention)
        }
    }

    fn alpha(img: &[u8], w: usize, x: usize, y: usize) -> u8 {
        img[4 * (y * w + x) + 3]
    }

    #[test]
    fn edges_land_on_their_pixels_and_the_inside_stays_clear() {
        // Top-left UVs: u right, v down, like the image.
        let uv = vec![
            Vec2::ZERO,
            Vec2::new(0.5, 0.0),
            Vec2::new(0.5, 0.5),
            Vec2::new(0.0, 0.5),
        ];
        let img = rasterize(&quad(uv, UvConvention::TopLeft), 0, &[], 16, 16);
        // The top edge (v = 0) is row 0; the right edge (u = 0.5) is column 8.
        assert!(alpha(&img, 16, 4, 0) > 0 && alpha(&img, 16, 8, 4) > 0);
        // The diagonal passes (4, 4); (6, 2) is inside a triangle, away from every edge.
        assert!(alpha(&img, 16, 4, 4) > 0);
        assert_eq!(alpha(&img, 16, 6, 2), 0);
        // Nothing beyond the layout.
        assert_eq!(alpha(&img, 16, 12, 12), 0);
    }

    #[test]
    fn bottom_left_uvs_are_flipped_and_mirrored_triangles_are_red() {
        // OBJ: v up, so v = 0 is the image's bottom row. Mirrored in u: negative area.
        let uv = vec![
            Vec2::new(0.5, 0.0),
            Vec2::ZERO,
            Vec2::new(0.0, 0.5),
            Vec2::new(0.5, 0.5),
        ];
        let prim = quad(uv.clone(), UvConvention::BottomLeft);
        let img = rasterize(&prim, 0, &[], 16, 16);
        assert!(alpha(&img, 16, 4, 15) > 0, "v = 0 on the bottom row");
        assert_eq!(alpha(&img, 16, 4, 0), 0);
        let c = triangle_colour([uv[0], uv[1], uv[2]], UvConvention::BottomLeft);
        assert_eq!(c, [255, 60, 60, 255]);
    }

    #[test]
    fn segments_are_clipped_to_the_image() {
        let size = Vec2::new(10.0, 10.0);
        assert_eq!(
            clip(Vec2::new(-5.0, 5.0), Vec2::new(15.0, 5.0), size),
            Some((Vec2::new(0.0, 5.0), Vec2::new(10.0, 5.0)))
        );
        assert_eq!(
            clip(Vec2::new(-5.0, -1.0), Vec2::new(15.0, -1.0), size),
            None
        );
        assert_eq!(clip(Vec2::new(f32::NAN, 0.0), Vec2::ONE, size), None);
        // A huge layout rasterises in bounded time: every edge is clipped first.
        let far = Vec2::splat(1e30);
        let prim = quad(
            vec![-far, far, Vec2::new(1e30, -1e30), Vec2::ZERO],
            UvConvention::TopLeft,
        );
        let img = rasterize(&prim, 0, &[(0, 0)], 64, 64);
        assert!(
            img.iter().any(|&b| b != 0),
            "the diagonal crosses the image"
        );
    }

    #[test]
    fn seams_are_drawn_over_the_edges_and_bad_input_is_skipped() {
        let uv = vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y];
        let mut prim = quad(uv, UvConvention::TopLeft);
        // Edge 2 of triangle 0 is the diagonal 2 → 0; a seam there is green.
        let img = rasterize(&prim, 0, &[(0, 2), (7, 0)], 8, 8);
        let k = 4 * (4 * 8 + 4);
        assert_eq!(&img[k..k + 4], &SEAM);
        // Out-of-range indices and a missing UV set draw nothing and do not panic.
        prim.indices.push(99);
        prim.indices.extend([99, 98]);
        let _ = rasterize(&prim, 0, &[], 8, 8);
        assert!(rasterize(&prim, 3, &[], 8, 8).iter().all(|&b| b == 0));
    }
}
