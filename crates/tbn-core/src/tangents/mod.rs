//! Tangent methods: one file each, one [`TangentMethod`] enum, one result type.
//!
//! Every method returns [`TangentFrames`]: a `Vec4` frame per output vertex in glTF's
//! convention (bitangent = cross(N, T.xyz) * w, w = ±1), a sparse remap of the corners that
//! use a copy of their vertex (the vertices split because their corners disagree), and a
//! [`TangentReport`] of the triangles that needed special handling.
//!
//! Guarantees shared by every method: no panic on any input that passes
//! [`Primitive::validate`], no NaN or infinity in the output, `|T.xyz| = 1` up to
//! rounding and `w ∈ {−1, +1}`. Where a method cannot derive a frame (no UV derivative,
//! degenerate or non-finite input) it falls back to [`basis::frame_from_normal`] (the
//! MikkTSpace methods keep its T with the w the C reference writes there, −1 where it has
//! no frame) and counts the corner in [`TangentReport::fallback_corners`].

mod assemble;
pub mod basis;
pub(crate) mod cpu;
pub mod face_derivatives;
mod frames;
mod index_hash;
mod lanes;
pub mod lengyel;
mod locality;
pub mod mikktspace;
#[cfg(feature = "reference")]
pub mod mikktspace_reference;
mod radix_sort;
pub mod seed;
mod vector;

use glam::{Vec2, Vec3, Vec4};

pub(crate) use assemble::{corners_from, frames_from, frames_per_vertex};
pub use frames::{Remap, TangentFrames, UNIT_TOLERANCE};

use crate::error::TangentError;
use crate::mesh::{MeshView, Primitive};

/// How Lengyel's method weights each face's contribution at a vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum FaceWeighting {
    /// Every face counts the same (unit per-face directions).
    Uniform,
    /// By the face's 3D area.
    Area,
    /// By the face's corner angle at the vertex (as MikkTSpace does).
    #[default]
    Angle,
}

/// Floating-point precision of the accumulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Precision {
    /// f32 throughout (default).
    #[default]
    F32,
    /// f64 per-face solves and accumulation (Seed and Lengyel); the result is rounded to f32.
    F64,
}

/// A tangent-frame generator.
///
/// Its name (`Display`, [`FromStr`](std::str::FromStr), serde) is the one the command
/// line, JSON reports and settings use, the weighting included for Lengyel
/// (`lengyel-angle`); [`TangentMethod::ALL`] lists every method once.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TangentMethod {
    /// The assignment's method, kept faithful: see [`seed`].
    Seed,
    /// Lengyel's accumulation with handedness: see [`lengyel`].
    Lengyel(FaceWeighting),
    /// Our implementation of Mikkelsen's algorithm: see [`mikktspace`].
    MikkTSpace,
    /// `bevy_mikktspace`, byte-exact with the C reference: see `mikktspace_reference`.
    MikkTSpaceReference,
    /// A frame from the normal alone (no UVs needed): see [`basis`].
    Basis,
}

impl TangentMethod {
    /// Every method, each Lengyel weighting apart, in the order tools list them.
    pub const ALL: [TangentMethod; 7] = [
        TangentMethod::Seed,
        TangentMethod::Lengyel(FaceWeighting::Uniform),
        TangentMethod::Lengyel(FaceWeighting::Area),
        TangentMethod::Lengyel(FaceWeighting::Angle),
        TangentMethod::MikkTSpace,
        TangentMethod::MikkTSpaceReference,
        TangentMethod::Basis,
    ];

    /// The name used on the command line, in JSON and in settings.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            TangentMethod::Seed => "seed",
            TangentMethod::Lengyel(FaceWeighting::Uniform) => "lengyel-uniform",
            TangentMethod::Lengyel(FaceWeighting::Area) => "lengyel-area",
            TangentMethod::Lengyel(FaceWeighting::Angle) => "lengyel-angle",
            TangentMethod::MikkTSpace => "mikktspace",
            TangentMethod::MikkTSpaceReference => "mikktspace-reference",
            TangentMethod::Basis => "basis",
        }
    }

    /// One line on what the method is, for help texts.
    #[must_use]
    pub fn about(self) -> &'static str {
        match self {
            TangentMethod::Seed => {
                "the assignment's method (B' = T' x N: w = -1 everywhere, no handedness)"
            }
            TangentMethod::Lengyel(FaceWeighting::Uniform) => {
                "Lengyel's accumulation with handedness, every face counted alike"
            }
            TangentMethod::Lengyel(FaceWeighting::Area) => {
                "Lengyel's accumulation with handedness, faces weighted by area"
            }
            TangentMethod::Lengyel(FaceWeighting::Angle) => {
                "Lengyel's accumulation with handedness, faces weighted by corner angle"
            }
            TangentMethod::MikkTSpace => "our MikkTSpace implementation",
            TangentMethod::MikkTSpaceReference => {
                "bevy_mikktspace, byte-exact with the C reference"
            }
            TangentMethod::Basis => "a frame from the normal alone (Duff et al. 2017)",
        }
    }

    /// Whether the method reads a UV set.
    #[must_use]
    pub fn needs_uvs(self) -> bool {
        !matches!(self, TangentMethod::Basis)
    }
}

impl std::fmt::Display for TangentMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is no [`TangentMethod`]'s.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown tangent method {name:?}; expected one of {}", TangentMethod::ALL.map(TangentMethod::name).join(", "))]
pub struct UnknownMethod {
    /// The name given.
    pub name: String,
}

impl std::str::FromStr for TangentMethod {
    type Err = UnknownMethod;

    /// Parses [`TangentMethod::name`]; `lengyel` alone is the angle weighting, as tbn
    /// named it before the weightings had names of their own.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "lengyel" {
            return Ok(TangentMethod::Lengyel(FaceWeighting::Angle));
        }
        TangentMethod::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownMethod { name: s.to_owned() })
    }
}

#[cfg(feature = "serde")]
impl serde::Serialize for TangentMethod {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for TangentMethod {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = <std::borrow::Cow<'de, str>>::deserialize(d)?;
        name.parse().map_err(serde::de::Error::custom)
    }
}

/// Options for [`generate`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TangentOptions {
    /// The method.
    pub method: TangentMethod,
    /// Which UV set to derive tangents from (the normal texture's `texCoord`).
    pub uv_set: usize,
    /// Accumulation precision (honoured by Seed and Lengyel).
    pub precision: Precision,
}

impl Default for TangentOptions {
    fn default() -> Self {
        TangentOptions {
            method: TangentMethod::MikkTSpace,
            uv_set: 0,
            precision: Precision::F32,
        }
    }
}

impl TangentOptions {
    /// Options for `method` on UV set 0 in f32.
    pub fn new(method: TangentMethod) -> Self {
        TangentOptions {
            method,
            ..Default::default()
        }
    }
}

/// What a method had to work around.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct TangentReport {
    /// Triangles with coincident positions or zero 3D area (they borrow frames or fall back).
    pub degenerate_triangles: Vec<u32>,
    /// Triangles whose UVs span no area, so they have no UV derivative.
    pub zero_uv_area_triangles: Vec<u32>,
    /// Triangles with a NaN or infinity in any attribute; excluded from every sum.
    pub non_finite_triangles: Vec<u32>,
    /// Corners the method had no frame for, given [`basis::frame_from_normal`] (by the
    /// MikkTSpace methods its T with the C reference's w there, −1 where it has no frame).
    pub fallback_corners: usize,
    /// Vertices no triangle refers to (given the basis frame of their normal).
    pub unreferenced_vertices: usize,
    /// The power of two positions were multiplied by, exactly, before the method ran
    /// (0 when no rescaling was needed). Directions do not depend on it.
    pub position_scale_exponent: i32,
}

/// Validated, preconditioned input shared by the methods.
pub(crate) struct Prepared<'a> {
    pub positions: std::borrow::Cow<'a, [Vec3]>,
    pub normals: &'a [Vec3],
    /// UVs in the bottom-left ("v up") convention: the caller's own when they are in it
    /// already, a converted copy otherwise; but the caller's own, in their convention,
    /// when `flip_v` is set. Read them through [`Prepared::uv`] where that can be.
    pub uvs: std::borrow::Cow<'a, [Vec2]>,
    /// `uvs` are top-left ("v down") and [`Prepared::uv`] turns them v up as it reads them
    /// (seed, Lengyel and MikkTSpace's direct path, which read each UV a few times, so
    /// need no converted copy; MikkTSpace's general path converts them: `v_up_uvs`).
    pub flip_v: bool,
    pub indices: &'a [u32],
    pub position_scale_exponent: i32,
    /// Every position, normal and UV is finite (the common case: no per-triangle test).
    pub all_finite: bool,
}

/// [`Prepared`]'s UVs, read v up: see [`Prepared::uv_reader`].
#[derive(Clone, Copy)]
pub(crate) struct UvReader<'a> {
    uvs: &'a [Vec2],
    /// v is read as `v · v_scale + v_offset`: (−1, 1) to flip, (1, −0) to keep.
    v_scale: f32,
    v_offset: f32,
}

impl<'a> UvReader<'a> {
    /// A reader of UVs that are v up already.
    pub fn v_up(uvs: &'a [Vec2]) -> Self {
        Self::new(uvs, false)
    }

    /// A reader of `uvs`, v up already, or top-left (glTF's origin) where `flip_v`.
    fn new(uvs: &'a [Vec2], flip_v: bool) -> Self {
        // Top-left (glTF) UVs read v up: v' = 1 − v, as `UvConvention::TopLeft.to_v_up`.
        let (v_scale, v_offset) = if flip_v { (-1.0, 1.0) } else { (1.0, -0.0) };
        UvReader {
            uvs,
            v_scale,
            v_offset,
        }
    }

    /// UV `i` in the bottom-left ("v up") convention, without a branch: flipped,
    /// `v·(−1) + 1` is exactly `1 − v`, the glTF top-left origin read v up
    /// (`UvConvention::TopLeft.to_v_up`, so the same bits as a converted copy); kept,
    /// `v·1 + (−0)` is exactly `v`, −0 included (`uv_reader_reads_as_to_v_up`).
    /// Brings UV `i` into the caches ahead of a [`UvReader::get`] ([`cpu::prefetch_at`]).
    #[inline(always)]
    pub fn prefetch(self, i: usize) {
        cpu::prefetch_at(self.uvs, i);
    }

    #[inline(always)]
    pub fn get(self, i: usize) -> Vec2 {
        let uv = self.uvs[i];
        Vec2::new(uv.x, uv.y * self.v_scale + self.v_offset)
    }
}

/// The largest of `|c|`'s bits over the components `c` of `values`. For non-negative
/// floats the bits order as the values do, and infinities and NaNs have the largest bits
/// of all, so the result is below `f32::INFINITY`'s bits exactly when every component is
/// finite, and then it is the bits of the largest magnitude: one branch-free pass.
#[inline(always)]
fn max_magnitude_bits<const N: usize>(values: impl Iterator<Item = [f32; N]>) -> u32 {
    values.fold(0, |m, v| {
        v.iter().fold(m, |m, c| m.max(c.to_bits() & 0x7fff_ffff))
    })
}

/// [`max_magnitude_bits`] of 3-vectors.
#[inline(always)]
fn max_magnitude_bits_3(values: &[Vec3]) -> u32 {
    max_magnitude_bits(values.iter().map(|v| v.to_array()))
}

/// [`max_magnitude_bits`] of 2-vectors.
#[inline(always)]
fn max_magnitude_bits_2(values: &[Vec2]) -> u32 {
    max_magnitude_bits(values.iter().map(|v| v.to_array()))
}

cpu::for_cpu! {
    /// [`max_magnitude_bits_3`] as `cpu`'s copy (AVX2 has an unsigned 32-bit max; SSE2
    /// does not).
    fn max_bits_3(values: &[Vec3]) -> u32 = max_magnitude_bits_3;
}

cpu::for_cpu! {
    /// [`max_magnitude_bits_2`] as `cpu`'s copy.
    fn max_bits_2(values: &[Vec2]) -> u32 = max_magnitude_bits_2;
}

/// The largest finite magnitude among the components of `positions`, and whether every
/// component is finite.
fn position_range(positions: &[Vec3]) -> (f32, bool) {
    let bits = max_bits_3(cpu::Cpu::detected(), positions);
    if bits < f32::INFINITY.to_bits() {
        return (f32::from_bits(bits), true);
    }
    let finite_max = positions
        .iter()
        .flat_map(|p| p.abs().to_array())
        .filter(|c| c.is_finite())
        .fold(0.0f32, f32::max);
    (finite_max, false)
}

/// Positions whose largest finite magnitude `max` lies in `[2^-16, 2^16]` are used as
/// they are; others are multiplied by an exact power of two so that it lands in
/// `[0.5, 1)`. Products of edge vectors then neither underflow (scale 1e-30) nor overflow
/// (1e30), and because power-of-two scaling is exact, the directions are unchanged
/// wherever the unscaled computation did not lose range.
fn rescale_positions(positions: &[Vec3], max: f32) -> (std::borrow::Cow<'_, [Vec3]>, i32) {
    if max == 0.0 || (2f32.powi(-16)..=2f32.powi(16)).contains(&max) {
        return (std::borrow::Cow::Borrowed(positions), 0);
    }
    let e = (max as f64).log2().floor() as i32 + 1;
    let scale = 2f64.powi(-e);
    let scaled = positions
        .iter()
        .map(|p| (p.as_dvec3() * scale).as_vec3())
        .collect();
    (std::borrow::Cow::Owned(scaled), -e)
}

impl<'a> Prepared<'a> {
    /// Checks `mesh` and moves its UVs to the v-up convention the methods work in;
    /// `rescale` brings far-out position scales into range (see `rescale_positions`).
    fn new(mesh: MeshView<'a>, method: TangentMethod, rescale: bool) -> Result<Self, TangentError> {
        mesh.validate()?;
        Ok(Self::new_valid(mesh, method, rescale))
    }

    /// [`Prepared::new`] for a mesh already known to pass [`MeshView::validate`].
    fn new_valid(mesh: MeshView<'a>, method: TangentMethod, rescale: bool) -> Self {
        // Methods that read UVs through `uv_reader` (MikkTSpace's general path converts
        // them itself: `v_up_uvs`).
        let reads_per_uv = matches!(
            method,
            TangentMethod::Seed | TangentMethod::Lengyel(_) | TangentMethod::MikkTSpace
        );
        let flip_v = reads_per_uv && mesh.uv_convention == crate::mesh::UvConvention::TopLeft;
        let uvs: std::borrow::Cow<'a, [Vec2]> = if !method.needs_uvs() {
            std::borrow::Cow::Borrowed(&[])
        } else if mesh.uv_convention == crate::mesh::UvConvention::BottomLeft || flip_v {
            // Already v up (`to_v_up` is the identity), or turned as they are read.
            std::borrow::Cow::Borrowed(mesh.uvs)
        } else {
            let conv = mesh.uv_convention;
            std::borrow::Cow::Owned(mesh.uvs.iter().map(|&uv| conv.to_v_up(uv)).collect())
        };
        let (max, positions_finite) = position_range(mesh.positions);
        let (positions, position_scale_exponent) = if rescale {
            rescale_positions(mesh.positions, max)
        } else {
            (std::borrow::Cow::Borrowed(mesh.positions), 0)
        };
        let finite_bits = |bits: u32| bits < f32::INFINITY.to_bits();
        let cpu = cpu::Cpu::detected();
        let all_finite = positions_finite
            && finite_bits(max_bits_3(cpu, mesh.normals))
            && finite_bits(max_bits_2(cpu, &uvs));
        Prepared {
            positions,
            normals: mesh.normals,
            uvs,
            flip_v,
            indices: mesh.indices,
            position_scale_exponent,
            all_finite,
        }
    }

    /// UV `i` in the bottom-left ("v up") convention.
    #[inline]
    pub fn uv(&self, i: usize) -> Vec2 {
        self.uv_reader().get(i)
    }

    /// Every UV v up, as a slice: the stored ones, or a converted copy where they are read
    /// through a flip.
    pub fn v_up_uvs(&self) -> std::borrow::Cow<'_, [Vec2]> {
        if self.flip_v {
            let reader = self.uv_reader();
            std::borrow::Cow::Owned((0..self.uvs.len()).map(|i| reader.get(i)).collect())
        } else {
            std::borrow::Cow::Borrowed(&self.uvs)
        }
    }

    /// [`Prepared::uv`] for a loop: the slice and the flip read once.
    #[inline]
    pub fn uv_reader(&self) -> UvReader<'_> {
        UvReader::new(&self.uvs, self.flip_v)
    }

    /// True when every attribute of triangle `t` is finite.
    #[inline(always)]
    pub fn triangle_is_finite(&self, t: usize) -> bool {
        self.all_finite
            || self.indices[3 * t..3 * t + 3].iter().all(|&i| {
                let i = i as usize;
                self.positions[i].is_finite()
                    && self.normals[i].is_finite()
                    && self.uvs.get(i).is_none_or(|uv| uv.is_finite())
            })
    }
}

/// Computes tangent frames for a primitive.
///
/// Needs: a primitive that passes [`Primitive::validate`]; for every method but
/// [`TangentMethod::Basis`], the UV set `options.uv_set`. Non-finite values and degenerate
/// triangles are allowed and handled as documented at each method.
///
/// # Errors
/// An invalid primitive, a missing UV set, or a method whose feature is off.
pub fn generate(
    primitive: &Primitive,
    options: &TangentOptions,
) -> Result<TangentFrames, TangentError> {
    primitive.validate()?;
    if options.method.needs_uvs() && primitive.uvs(options.uv_set).is_none() {
        return Err(TangentError::MissingUvSet {
            set: options.uv_set,
            available: primitive.uv_sets.len(),
        });
    }
    // `primitive.validate` covers every check of `MeshView::validate` on its view.
    generate_valid(
        primitive.view(options.uv_set),
        options.method,
        options.precision,
    )
}

/// Computes tangent frames for a mesh in buffers the caller owns, such as a bevy or wgpu
/// mesh's vertex streams:
///
/// ```
/// # use glam::{Vec2, Vec3};
/// use tbn_core::{MeshView, Precision, TangentMethod, UvConvention};
/// # let positions = [Vec3::ZERO, Vec3::X, Vec3::Y];
/// # let normals = [Vec3::Z; 3];
/// # let uvs = [Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0), Vec2::ZERO];
/// # let indices = [0, 1, 2];
/// let mesh = MeshView { positions: &positions, normals: &normals, uvs: &uvs, indices: &indices, uv_convention: UvConvention::TopLeft };
/// let frames = tbn_core::generate_view(mesh, TangentMethod::MikkTSpace, Precision::F32)?;
/// // Split where corners disagree: `indices` but at the corners in `frames.remapped`.
/// let new_indices = frames.indices(&indices)?;
/// let tangents = frames.tangents;
/// # assert_eq!(tangents[0], glam::Vec4::new(1.0, 0.0, 0.0, 1.0));
/// # Ok::<(), tbn_core::TangentError>(())
/// ```
///
/// Expand the other vertex streams to the output vertices with
/// [`TangentFrames::expand`]. The UVs are `mesh.uvs` (empty for [`TangentMethod::Basis`]).
///
/// # Errors
/// Counts or indices that do not fit ([`MeshView::validate`]), missing UVs for a method
/// that needs them, or a method whose feature is off.
pub fn generate_view(
    mesh: MeshView<'_>,
    method: TangentMethod,
    precision: Precision,
) -> Result<TangentFrames, TangentError> {
    if method.needs_uvs() && mesh.uvs.len() != mesh.positions.len() {
        return Err(TangentError::MissingUvSet {
            set: 0,
            available: usize::from(!mesh.uvs.is_empty()),
        });
    }
    mesh.validate()?;
    generate_valid(mesh, method, precision)
}

/// [`generate_view`] for a mesh that passes [`MeshView::validate`] and has UVs where the
/// method needs them.
fn generate_valid(
    mesh: MeshView<'_>,
    method: TangentMethod,
    precision: Precision,
) -> Result<TangentFrames, TangentError> {
    #[cfg(not(feature = "reference"))]
    if method == TangentMethod::MikkTSpaceReference {
        return Err(TangentError::FeatureDisabled {
            method: "mikktspace-reference",
            feature: "reference",
        });
    }
    // Every method but the reference and the basis works on range-safe positions; users
    // of the reference want the C implementation's exact bits, and the basis reads none.
    let rescale = !matches!(
        method,
        TangentMethod::MikkTSpaceReference | TangentMethod::Basis
    );
    let input = Prepared::new_valid(mesh, method, rescale);
    Ok(match method {
        TangentMethod::Seed => seed::generate(&input, precision),
        TangentMethod::Lengyel(weighting) => lengyel::generate(&input, weighting, precision),
        TangentMethod::MikkTSpace => mikktspace::generate(&input),
        #[cfg(feature = "reference")]
        TangentMethod::MikkTSpaceReference => mikktspace_reference::generate(&input),
        // Refused above without the feature; the basis is the defined stand-in.
        #[cfg(not(feature = "reference"))]
        TangentMethod::MikkTSpaceReference => basis::generate(&input),
        TangentMethod::Basis => basis::generate(&input),
    })
}

/// [`TangentMethod::MikkTSpace`]'s frames, one per corner: what [`generate_corners`]
/// returns.
#[derive(Clone, Debug, PartialEq)]
pub struct CornerTangents {
    /// The frame of corner `k` of triangle `t` at `3·t + k`, in glTF's convention
    /// (bitangent = cross(N, T.xyz)·w, w = ±1).
    pub tangents: Vec<Vec4>,
    /// As [`TangentFrames::report`], but `unreferenced_vertices` is 0: there is no
    /// per-vertex output to give them a frame.
    pub report: TangentReport,
}

/// Our MikkTSpace with one frame per corner and no split bookkeeping, for callers who
/// re-index their vertices themselves (as with meshoptimizer's `generate_tangents`).
///
/// Needs what [`generate_view`] needs. Corner `c`'s frame is bit for bit the one
/// [`generate_view`] gives it (`frames.corner(c)`), fallbacks included.
///
/// ```
/// # use glam::{Vec2, Vec3};
/// use tbn_core::{MeshView, UvConvention};
/// # let positions = [Vec3::ZERO, Vec3::X, Vec3::Y];
/// # let normals = [Vec3::Z; 3];
/// # let uvs = [Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0), Vec2::ZERO];
/// # let indices = [0, 1, 2];
/// let mesh = MeshView { positions: &positions, normals: &normals, uvs: &uvs, indices: &indices, uv_convention: UvConvention::TopLeft };
/// let corners = tbn_core::generate_corners(mesh)?.tangents;
/// assert_eq!(corners.len(), indices.len());
/// # assert_eq!(corners[0], glam::Vec4::new(1.0, 0.0, 0.0, 1.0));
/// # Ok::<(), tbn_core::TangentError>(())
/// ```
///
/// # Errors
/// As [`generate_view`].
pub fn generate_corners(mesh: MeshView<'_>) -> Result<CornerTangents, TangentError> {
    if mesh.uvs.len() != mesh.positions.len() {
        return Err(TangentError::MissingUvSet {
            set: 0,
            available: usize::from(!mesh.uvs.is_empty()),
        });
    }
    let input = Prepared::new(mesh, TangentMethod::MikkTSpace, true)?;
    let (tangents, report) = mikktspace::generate_corners(&input);
    Ok(CornerTangents { tangents, report })
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::mesh::UvConvention;

    /// Both copies of the finiteness scan (AVX2 where the CPU has it) give the largest
    /// magnitude's bits, as a plain loop does, over lengths that leave every remainder of
    /// the vector loop, with NaNs, infinities, signed zeros and sub-normals placed at
    /// random.
    #[test]
    fn max_magnitude_bits_equals_a_plain_loop_on_both_copies() {
        let mut next = lanes::testing::xorshift(0x9e37_79b9_7f4a_7c15);
        let mut value = || {
            let r = next();
            match r % 2000 {
                0 => f32::NAN,
                1 => f32::NEG_INFINITY,
                2..40 => -0.0,
                40..80 => f32::from_bits((r >> 40) as u32 & 0x007f_ffff),
                _ => f32::from_bits((r >> 32) as u32 & 0xbfff_ffff) % 1e6,
            }
        };
        let mut non_finite = 0;
        for len in 0..300 {
            let v3: Vec<Vec3> = (0..len)
                .map(|_| Vec3::new(value(), value(), value()))
                .collect();
            let v2: Vec<Vec2> = (0..len).map(|_| Vec2::new(value(), value())).collect();
            let plain = |c: &[f32]| c.iter().map(|c| c.to_bits() & 0x7fff_ffff).max();
            let want3 = plain(&v3.iter().flat_map(|v| v.to_array()).collect::<Vec<_>>());
            let want2 = plain(&v2.iter().flat_map(|v| v.to_array()).collect::<Vec<_>>());
            for cpu in [cpu::Cpu::detected(), cpu::Cpu::baseline()] {
                assert_eq!(max_bits_3(cpu, &v3), want3.unwrap_or(0), "{len} {cpu:?}");
                assert_eq!(max_bits_2(cpu, &v2), want2.unwrap_or(0), "{len} {cpu:?}");
            }
            non_finite += usize::from(want3.unwrap_or(0) >= f32::INFINITY.to_bits());
        }
        // Both finite and non-finite inputs, of every length class.
        assert!(non_finite > 50 && non_finite < 250, "{non_finite}");
    }

    /// The branch-free reader gives `to_v_up`'s bits in both conventions: signed zeros,
    /// sub-normals, values on both sides of 1 and huge ones; u is never touched.
    #[test]
    fn uv_reader_reads_as_to_v_up() {
        let mut next = lanes::testing::xorshift(0x2545_f491_4f6c_dd1d);
        let mut uvs = vec![
            Vec2::new(-0.0, -0.0),
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(-1.0, 2.0),
            Vec2::new(1e-45, -1e-45),
            Vec2::new(f32::MAX, -f32::MAX),
            Vec2::new(0.5, 1.0 - f32::EPSILON / 2.0),
        ];
        let mut value = || {
            let r = next();
            let scale = [1e-40, 1e-8, 1.0, 3.0, 1e30][(r % 5) as usize];
            ((r >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * scale
        };
        uvs.extend((0..10_000).map(|_| Vec2::new(value(), value())));
        for convention in [UvConvention::BottomLeft, UvConvention::TopLeft] {
            let reader = UvReader::new(&uvs, convention == UvConvention::TopLeft);
            for (i, &uv) in uvs.iter().enumerate() {
                let bits = |v: Vec2| v.to_array().map(f32::to_bits);
                assert_eq!(
                    bits(reader.get(i)),
                    bits(convention.to_v_up(uv)),
                    "{uv} {convention:?}"
                );
            }
        }
    }

    #[test]
    fn every_method_parses_back_from_its_name() {
        for m in TangentMethod::ALL {
            assert_eq!(m.name().parse::<TangentMethod>(), Ok(m));
            assert_eq!(m.to_string(), m.name());
            assert!(!m.about().is_empty());
        }
        // The names are distinct.
        let mut names = TangentMethod::ALL.map(TangentMethod::name).to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), TangentMethod::ALL.len());
        assert_eq!(
            "lengyel".parse::<TangentMethod>(),
            Ok(TangentMethod::Lengyel(FaceWeighting::Angle))
        );
        let e = "mikkt".parse::<TangentMethod>().unwrap_err();
        assert!(e.to_string().contains("lengyel-area"), "{e}");
    }
}
