//! What to draw and how: the views, the per-render options and the upload options.

use tbn_core::policy::TangentPolicy;
use tbn_core::{Primitive, TangentMethod};

/// What to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum View {
    /// The assignment's normal mapping (Lambert eye-light with the decoded texel).
    Lit,
    /// The same lighting with the interpolated vertex normal: no normal map.
    LitFlat,
    /// The assignment's Figure 2: left without, right with normal mapping, same camera.
    Compare,
    /// World-space tangent as colour.
    Tangent,
    /// World-space bitangent, cross(N, T)·w, as colour.
    Bitangent,
    /// World-space normal as colour.
    Normal,
    /// Handedness: green where w = +1, red where w = −1.
    Handedness,
    /// UVs with a checker.
    Uv,
    /// The decoded tangent-space texel as colour.
    TexelNormal,
    /// The perturbed (shading) normal in world space as colour.
    ShadingNormal,
    /// Per-vertex angle between two tangent methods as a heat map.
    MethodDiff,
}

impl View {
    /// Every view, in CLI order.
    pub const ALL: [View; 11] = [
        View::Lit,
        View::LitFlat,
        View::Compare,
        View::Tangent,
        View::Bitangent,
        View::Normal,
        View::Handedness,
        View::Uv,
        View::TexelNormal,
        View::ShadingNormal,
        View::MethodDiff,
    ];

    /// The CLI name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            View::Lit => "lit",
            View::LitFlat => "lit-flat",
            View::Compare => "compare",
            View::Tangent => "tangent",
            View::Bitangent => "bitangent",
            View::Normal => "normal",
            View::Handedness => "handedness",
            View::Uv => "uv",
            View::TexelNormal => "texel-normal",
            View::ShadingNormal => "shading-normal",
            View::MethodDiff => "method-diff",
        }
    }

    /// The view of a CLI name.
    #[must_use]
    pub fn from_name(name: &str) -> Option<View> {
        View::ALL.into_iter().find(|v| v.name() == name)
    }

    /// Whether the view reads tangents (so every primitive gets them, normal map or not).
    #[must_use]
    pub fn needs_tangents(self) -> bool {
        matches!(
            self,
            View::Tangent
                | View::Bitangent
                | View::Handedness
                | View::ShadingNormal
                | View::MethodDiff
        )
    }
}

impl std::fmt::Display for View {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is no [`View`]'s.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown view {name:?}; expected one of {}", View::ALL.map(View::name).join(", "))]
pub struct UnknownView {
    /// The name given.
    pub name: String,
}

impl std::str::FromStr for View {
    type Err = UnknownView;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        View::from_name(s).ok_or_else(|| UnknownView { name: s.to_owned() })
    }
}

/// Where the normal-mapped lighting happens.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum ShadingSpace {
    /// The assignment: the eye vector moves into tangent space in the vertex shader.
    #[default]
    Tangent,
    /// The texel moves into view space with the interpolated TBN per fragment.
    World,
}

/// T/B/N line overlay (tangent red, bitangent green, normal blue).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineOptions {
    /// Draw tangents.
    pub tangent: bool,
    /// Draw bitangents (cross(N, T)·w).
    pub bitangent: bool,
    /// Draw normals.
    pub normal: bool,
    /// Line length as a fraction of the scene's world-space bounding radius: a world
    /// length, the same on screen whatever the nodes' scale (see [`crate::line_vertices`]).
    pub length: f32,
    /// Draw the frame of every n-th vertex (1 = all).
    pub every: usize,
    /// Colour frames with w = −1 differently (tangent magenta, bitangent yellow).
    pub handedness: bool,
    /// Only this primitive (index in upload order); all when `None`.
    pub primitive: Option<usize>,
}

impl Default for LineOptions {
    fn default() -> Self {
        LineOptions {
            tangent: true,
            bitangent: true,
            normal: true,
            length: 0.05,
            every: 1,
            handedness: true,
            primitive: None,
        }
    }
}

/// Per-render options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// The view.
    pub view: View,
    /// Tangent- or world-space lighting for the lit views.
    pub shading_space: ShadingSpace,
    /// Read normal maps as DirectX ("green down").
    pub flip_green: bool,
    /// Cull the back faces of single-sided glTF materials, as an engine would (`false`
    /// draws every face, to see through a mesh or find flipped winding).
    pub cull_back_faces: bool,
    /// Multiplies every material's normal scale (x and y of the decoded texel); 1 keeps
    /// the file's `normalTexture.scale`.
    pub normal_scale: f32,
    /// Top of the method-diff heat scale, degrees.
    pub diff_max_deg: f32,
    /// Background colour (linear RGBA).
    pub background: [f64; 4],
    /// T/B/N lines over the mesh.
    pub lines: Option<LineOptions>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            view: View::Lit,
            shading_space: ShadingSpace::Tangent,
            flip_green: false,
            normal_scale: 1.0,
            cull_back_faces: true,
            diff_max_deg: 5.0,
            background: [0.02, 0.02, 0.025, 1.0],
            lines: None,
        }
    }
}

/// Options for turning a scene into GPU meshes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UploadOptions {
    /// `None`: the Auto policy (stored tangents if valid, else MikkTSpace where a normal map
    /// needs them). `Some(m)`: method `m` for every primitive that needs tangents.
    pub method: Option<TangentMethod>,
    /// Give every primitive tangents, normal map or not (for the frame debug views).
    pub all_tangents: bool,
    /// Also upload an explicit bitangent stream (to reproduce the assignment).
    pub explicit_bitangents: bool,
    /// For the method-diff view: the method compared with the tangents in use.
    pub diff_against: Option<TangentMethod>,
    /// Read normal maps as two-channel (x and y only, z rebuilt as √(1 − x² − y²)), as
    /// BC5-style maps store them. Set at upload, not per render, because the mip levels are
    /// built from the vectors the map is read as.
    pub two_channel: bool,
}

impl Default for UploadOptions {
    fn default() -> Self {
        UploadOptions {
            method: None,
            all_tangents: false,
            explicit_bitangents: false,
            diff_against: Some(TangentMethod::MikkTSpace),
            two_channel: false,
        }
    }
}

impl UploadOptions {
    /// The tangent policy these options ask for on `primitive`: `method` everywhere it is
    /// needed (everywhere with `all_tangents`), else the Auto policy; with `all_tangents`
    /// and no method, stored tangents where there are some (they are what a frame view
    /// should show), MikkTSpace elsewhere.
    #[must_use]
    pub fn policy(&self, primitive: &Primitive) -> TangentPolicy {
        match self.method {
            Some(m) if self.all_tangents => TangentPolicy::Always(m),
            Some(m) => TangentPolicy::Regenerate(m),
            None if self.all_tangents && primitive.tangents.is_none() => {
                TangentPolicy::Always(TangentMethod::MikkTSpace)
            }
            None => TangentPolicy::Auto,
        }
    }
}
