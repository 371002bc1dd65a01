//! The tangent methods as the command line names them.

use clap::ValueEnum;

/// The tangent methods, by their CLI names.
#[derive(Clone, Copy, ValueEnum)]
pub enum MethodArg {
    /// The assignment's method (B' = T' x N: w = -1 everywhere, no handedness).
    Seed,
    /// Lengyel's accumulation with handedness, angle-weighted.
    Lengyel,
    /// Our MikkTSpace implementation.
    Mikktspace,
    /// bevy_mikktspace, byte-exact with the C reference.
    MikktspaceReference,
    /// A frame from the normal alone (Duff et al. 2017).
    Basis,
}

impl MethodArg {
    /// The method this name selects.
    pub fn method(self) -> tbn_core::TangentMethod {
        use tbn_core::TangentMethod as M;
        match self {
            MethodArg::Seed => M::Seed,
            MethodArg::Lengyel => M::Lengyel(tbn_core::FaceWeighting::Angle),
            MethodArg::Mikktspace => M::MikkTSpace,
            MethodArg::MikktspaceReference => M::MikkTSpaceReference,
            MethodArg::Basis => M::Basis,
        }
    }
}
