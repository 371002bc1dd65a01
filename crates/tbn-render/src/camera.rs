//! Cameras: an orbit camera fitted to the scene's bounds, and a front orthographic camera
//! for tests.

use glam::{Mat4, Vec3};

/// Axis-aligned bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Minimum corner.
    pub min: Vec3,
    /// Maximum corner.
    pub max: Vec3,
}

impl Bounds {
    /// Bounds of a set of points (a unit cube at the origin when empty).
    #[must_use]
    pub fn of(points: impl IntoIterator<Item = Vec3>) -> Self {
        let mut min = Vec3::splat(f32::INFINITY);
        let mut max = Vec3::splat(f32::NEG_INFINITY);
        for p in points {
            min = min.min(p);
            max = max.max(p);
        }
        if min.cmpgt(max).any() {
            return Bounds {
                min: Vec3::splat(-0.5),
                max: Vec3::splat(0.5),
            };
        }
        Bounds { min, max }
    }

    /// Centre.
    #[must_use]
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Radius of the bounding sphere around the centre (at least a tiny positive value).
    #[must_use]
    pub fn radius(&self) -> f32 {
        ((self.max - self.min).length() * 0.5).max(1e-6)
    }
}

/// How the camera projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Perspective with a vertical field of view in radians.
    Perspective {
        /// Vertical field of view, radians.
        fov_y: f32,
    },
    /// Orthographic with the given half height of the view volume.
    Orthographic {
        /// Half the visible height, in world units.
        half_height: f32,
    },
}

/// A camera: where the eye is, what it looks at, and how it projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position (world space).
    pub eye: Vec3,
    /// Point looked at.
    pub target: Vec3,
    /// Up direction.
    pub up: Vec3,
    /// Projection.
    pub projection: Projection,
    /// Near plane distance.
    pub near: f32,
    /// Far plane distance.
    pub far: f32,
}

impl Camera {
    /// An orbit camera around the bounds' centre: `yaw` around +Y and `pitch` above the
    /// horizon (radians, yaw 0 looks along −Z from +Z), at `distance` bounding radii, with a
    /// 45° vertical field of view (a distance of 2.7 radii fits the bounding sphere).
    #[must_use]
    pub fn orbit(bounds: Bounds, yaw: f32, pitch: f32, distance: f32) -> Self {
        let r = bounds.radius();
        let dir = Vec3::new(
            yaw.sin() * pitch.cos(),
            pitch.sin(),
            yaw.cos() * pitch.cos(),
        );
        let d = distance.max(1.01) * r;
        Camera {
            eye: bounds.center() + dir * d,
            target: bounds.center(),
            up: Vec3::Y,
            projection: Projection::Perspective {
                fov_y: 45f32.to_radians(),
            },
            near: (d - r).max(d * 1e-3),
            far: d + r,
        }
    }

    /// Looking along −Z at the bounds from the front, orthographic, fitted to them.
    #[must_use]
    pub fn front_ortho(bounds: Bounds) -> Self {
        let r = bounds.radius();
        Camera {
            eye: bounds.center() + Vec3::Z * 2.0 * r,
            target: bounds.center(),
            up: Vec3::Y,
            projection: Projection::Orthographic { half_height: r },
            near: r * 0.5,
            far: r * 3.5,
        }
    }

    /// World-to-view matrix (right-handed, the eye looks along −Z).
    #[must_use]
    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye, self.target, self.up)
    }

    /// View-to-clip matrix for wgpu's depth range 0..1.
    #[must_use]
    pub fn projection(&self, aspect: f32) -> Mat4 {
        use glam::camera::rh::proj::directx;
        match self.projection {
            Projection::Perspective { fov_y } => {
                directx::perspective(fov_y, aspect, self.near, self.far)
            }
            Projection::Orthographic { half_height } => {
                let hw = half_height * aspect;
                directx::orthographic(-hw, hw, -half_height, half_height, self.near, self.far)
            }
        }
    }
}
