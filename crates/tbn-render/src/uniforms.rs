//! The uniform blocks of `shaders/normal_map.wgsl` and `shaders/debug_lines.wgsl`, and the
//! material flags and view ids the mesh shader switches on. Each constant here has a
//! twin of the same name in the WGSL; `tests/shaders.rs` reads the shader with naga and
//! checks that both sides agree.

use crate::options::View;

/// The normal map is DirectX ("green down"): y is negated after decoding.
pub(crate) const FLAG_FLIP_GREEN: u32 = 1;
/// The normal map is two-channel: z is rebuilt from x and y.
pub(crate) const FLAG_TWO_CHANNEL: u32 = 2;
/// The material has a base colour texture.
pub(crate) const FLAG_BASE_TEXTURE: u32 = 4;
/// Back faces are lit with the reversed frame (glTF `doubleSided`).
pub(crate) const FLAG_DOUBLE_SIDED: u32 = 8;

/// `fs_debug`'s views.
pub(crate) const VIEW_TANGENT: u32 = 0;
pub(crate) const VIEW_BITANGENT: u32 = 1;
pub(crate) const VIEW_NORMAL: u32 = 2;
pub(crate) const VIEW_HANDEDNESS: u32 = 3;
pub(crate) const VIEW_UV: u32 = 4;
pub(crate) const VIEW_TEXEL_NORMAL: u32 = 5;
pub(crate) const VIEW_SHADING_NORMAL: u32 = 6;

/// The id `fs_debug` switches on for `view` (the lit views ignore it).
pub(crate) fn view_id(view: View) -> u32 {
    match view {
        View::Tangent => VIEW_TANGENT,
        View::Bitangent => VIEW_BITANGENT,
        View::Normal => VIEW_NORMAL,
        View::Handedness => VIEW_HANDEDNESS,
        View::Uv => VIEW_UV,
        View::TexelNormal => VIEW_TEXEL_NORMAL,
        View::ShadingNormal | View::Lit | View::LitFlat | View::Compare | View::MethodDiff => {
            VIEW_SHADING_NORMAL
        }
    }
}

/// `Camera` in the shaders.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct CameraUniform {
    pub(crate) view: [[f32; 4]; 4],
    pub(crate) proj: [[f32; 4]; 4],
}

/// `Object` in the shaders.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct ObjectUniform {
    pub(crate) model_view: [[f32; 4]; 4],
    /// Inverse transpose of `model_view`, for normals under non-uniform scale.
    pub(crate) normal_matrix: [[f32; 4]; 4],
    pub(crate) model: [[f32; 4]; 4],
    /// Inverse transpose of `model`.
    pub(crate) model_normal: [[f32; 4]; 4],
}

impl ObjectUniform {
    /// The matrices of a primitive placed by `model` and seen through `view`.
    pub(crate) fn new(view: glam::Mat4, model: glam::Mat4) -> Self {
        let mv = view * model;
        ObjectUniform {
            model_view: mv.to_cols_array_2d(),
            normal_matrix: mv.inverse().transpose().to_cols_array_2d(),
            model: model.to_cols_array_2d(),
            model_normal: model.inverse().transpose().to_cols_array_2d(),
        }
    }
}

/// `Material` in `normal_map.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct MaterialUniform {
    pub(crate) base_color: [f32; 4],
    /// `KHR_texture_transform` of the normal texture, as matrix columns (padded).
    pub(crate) normal_uv: [[f32; 4]; 3],
    /// `KHR_texture_transform` of the base colour texture.
    pub(crate) base_uv: [[f32; 4]; 3],
    pub(crate) normal_scale: f32,
    pub(crate) flags: u32,
    pub(crate) view: u32,
    pub(crate) diff_max_deg: f32,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    fn module(source: &str) -> naga::Module {
        naga::front::wgsl::parse_str(source).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The value of the WGSL `const NAME: u32`.
    fn constant(m: &naga::Module, name: &str) -> u32 {
        let c = m
            .constants
            .iter()
            .map(|(_, c)| c)
            .find(|c| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("the shader has no constant {name}"));
        match m.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v,
            ref e => panic!("{name} is {e:?}, not a u32 literal"),
        }
    }

    /// Size and member offsets of the WGSL struct `name`.
    fn layout(m: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
        let ty = m
            .types
            .iter()
            .map(|(_, t)| t)
            .find(|t| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("the shader has no struct {name}"));
        match &ty.inner {
            naga::TypeInner::Struct { members, span } => (
                *span,
                members
                    .iter()
                    .map(|s| (s.name.clone().unwrap_or_default(), s.offset))
                    .collect(),
            ),
            other => panic!("{name} is {other:?}"),
        }
    }

    fn offsets(fields: &[(&str, usize)]) -> Vec<(String, u32)> {
        fields
            .iter()
            .map(|&(n, o)| (n.to_owned(), o as u32))
            .collect()
    }

    #[test]
    fn flags_and_view_ids_match_the_mesh_shader() {
        let m = module(crate::pipelines::MESH_SHADER);
        for (name, value) in [
            ("FLAG_FLIP_GREEN", FLAG_FLIP_GREEN),
            ("FLAG_TWO_CHANNEL", FLAG_TWO_CHANNEL),
            ("FLAG_BASE_TEXTURE", FLAG_BASE_TEXTURE),
            ("FLAG_DOUBLE_SIDED", FLAG_DOUBLE_SIDED),
            ("VIEW_TANGENT", VIEW_TANGENT),
            ("VIEW_BITANGENT", VIEW_BITANGENT),
            ("VIEW_NORMAL", VIEW_NORMAL),
            ("VIEW_HANDEDNESS", VIEW_HANDEDNESS),
            ("VIEW_UV", VIEW_UV),
            ("VIEW_TEXEL_NORMAL", VIEW_TEXEL_NORMAL),
            ("VIEW_SHADING_NORMAL", VIEW_SHADING_NORMAL),
        ] {
            assert_eq!(constant(&m, name), value, "{name}");
        }
    }

    #[test]
    fn uniform_structs_match_the_shaders() {
        let camera = offsets(&[
            ("view", offset_of!(CameraUniform, view)),
            ("proj", offset_of!(CameraUniform, proj)),
        ]);
        let object = offsets(&[
            ("model_view", offset_of!(ObjectUniform, model_view)),
            ("normal_matrix", offset_of!(ObjectUniform, normal_matrix)),
            ("model", offset_of!(ObjectUniform, model)),
            ("model_normal", offset_of!(ObjectUniform, model_normal)),
        ]);
        let n = offset_of!(MaterialUniform, normal_uv);
        let b = offset_of!(MaterialUniform, base_uv);
        let material = offsets(&[
            ("base_color", offset_of!(MaterialUniform, base_color)),
            ("normal_uv_0", n),
            ("normal_uv_1", n + 16),
            ("normal_uv_2", n + 32),
            ("base_uv_0", b),
            ("base_uv_1", b + 16),
            ("base_uv_2", b + 32),
            ("normal_scale", offset_of!(MaterialUniform, normal_scale)),
            ("flags", offset_of!(MaterialUniform, flags)),
            ("view", offset_of!(MaterialUniform, view)),
            ("diff_max_deg", offset_of!(MaterialUniform, diff_max_deg)),
        ]);
        let mesh = module(crate::pipelines::MESH_SHADER);
        let lines = module(crate::pipelines::LINES_SHADER);
        for m in [&mesh, &lines] {
            assert_eq!(
                layout(m, "Camera"),
                (size_of::<CameraUniform>() as u32, camera.clone())
            );
            assert_eq!(
                layout(m, "Object"),
                (size_of::<ObjectUniform>() as u32, object.clone())
            );
        }
        assert_eq!(
            layout(&mesh, "Material"),
            (size_of::<MaterialUniform>() as u32, material)
        );
    }
}
