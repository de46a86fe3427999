//! Geometry: everything with a shape, in metres, as plain meshes that know nothing of glTF.
//! `bezier` evaluates and tessellates the bicubic patches, `lamina` places a petal's or leaf's
//! 16 control points from its table shape, `peltate` makes the round blade attached at its
//! centre (the lotus leaf) from several patches, `stem` builds the chained frustums and the receptacle,
//! `tube` sweeps stalks (filaments, styles, the column), `solid` revolves small round organs,
//! `organs` grows stamens, pistil, calyx, seed head and column from their table blocks, and
//! `plant` puts every organ in its place.

pub mod axis;
pub mod bezier;
pub mod intersect;
pub mod lamina;
pub mod organs;
pub mod peltate;
pub mod plant;
pub mod solid;
pub mod stem;
pub mod surface;
pub mod tangents;
pub mod tube;

pub use surface::Surface;
