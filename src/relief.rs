//! Vein relief as tangent-space normal maps. Veins stand out of a lamina as ridges; a normal map
//! lets them catch the light without adding triangles. The height signal is the very vein field
//! that colours the texture (`texture::petal_vein_height`, `leaves::relief_height`), so a vein's
//! tint and its ridge coincide. Pure image code: the scene decides which material gets a map.
//!
//! Convention (glTF 2.0, §3.9.3 `normalTexture`): RGB = (n + 1)/2 in tangent space, +X along
//! increasing texture u (image right), +Y up the image (decreasing v), +Z out of the surface.
//! The tangents that go with them are MikkTSpace's, written with the mesh (`geometry::tangents`).

use image::{Rgb, RgbImage};

/// Edge length of the normal maps written, pixels: the vein ridges are a few texels wide at this
/// size, and a smooth signal gains nothing from more.
pub const NORMAL_MAP_SIZE: usize = 256;

/// A `size`² height field (row-major, row 0 at the image top, values about [0, 1]) as a normal
/// map whose slope is `relief` × the height difference per texel. Borders are clamped (a
/// lamina's texture does not wrap around its outline).
pub fn normal_map(height: &[f32], size: usize, relief: f32) -> RgbImage {
    assert_eq!(height.len(), size * size, "a square height field");
    let at = |x: i64, y: i64| {
        let cx = x.clamp(0, size as i64 - 1) as usize;
        let cy = y.clamp(0, size as i64 - 1) as usize;
        height[cy * size + cx]
    };
    RgbImage::from_fn(size as u32, size as u32, |x, y| {
        let (x, y) = (x as i64, y as i64);
        let d_dx = 0.5 * (at(x + 1, y) - at(x - 1, y));
        let d_drow = 0.5 * (at(x, y + 1) - at(x, y - 1));
        // Surface z = h(x, Y) with Y = −row: n ∝ (−∂h/∂x, −∂h/∂Y, 1) = (−∂h/∂x, ∂h/∂row, 1).
        let n = glam::Vec3::new(-relief * d_dx, relief * d_drow, 1.0).normalize();
        Rgb([n.x, n.y, n.z].map(|c| crate::fastmath::round_f32((c * 0.5 + 0.5) * 255.0) as u8))
    })
}

/// Averages `factor`×`factor` blocks of a `size`² field (`size` a multiple of `factor`).
pub fn downsample(field: &[f32], size: usize, factor: usize) -> Vec<f32> {
    assert!(
        factor > 0 && size.is_multiple_of(factor),
        "a whole number of blocks"
    );
    let out = size / factor;
    let weight = 1.0 / (factor * factor) as f32;
    let mut result = vec![0.0; out * out];
    for y in 0..size {
        for x in 0..size {
            result[(y / factor) * out + x / factor] += field[y * size + x] * weight;
        }
    }
    result
}

/// Decodes a normal-map texel back to its unit vector (tests and the preview renderer).
pub fn decode(texel: Rgb<u8>) -> glam::Vec3 {
    glam::Vec3::from_array(texel.0.map(|c| c as f32 / 255.0 * 2.0 - 1.0)).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_field_points_straight_out() {
        let map = normal_map(&[0.3; 16], 4, 5.0);
        for texel in map.pixels() {
            assert_eq!(texel.0, [128, 128, 255]);
        }
    }

    #[test]
    fn a_ramp_tilts_the_normal_against_its_slope_by_the_analytic_angle() {
        // h = x / 10 rising to the right, relief 2: slope 0.2 per texel, so the normal leans
        // left (−X) by atan(0.2) and not at all along Y.
        let size = 8;
        let field: Vec<f32> = (0..size * size).map(|i| (i % size) as f32 / 10.0).collect();
        let map = normal_map(&field, size, 2.0);
        let n = decode(*map.get_pixel(4, 4));
        let expected = glam::Vec3::new(-0.2, 0.0, 1.0).normalize();
        assert!((n - expected).length() < 0.01, "{n} vs {expected}");
        // Rising down the image (towards +row) is falling towards +Y: the normal leans +Y.
        let field: Vec<f32> = (0..size * size).map(|i| (i / size) as f32 / 10.0).collect();
        let n = decode(*normal_map(&field, size, 2.0).get_pixel(4, 4));
        assert!(n.y > 0.19 && n.x.abs() < 0.01, "{n}");
    }

    #[test]
    fn downsampling_keeps_the_mean() {
        let field: Vec<f32> = (0..64).map(|i| i as f32).collect();
        let half = downsample(&field, 8, 2);
        assert_eq!(half.len(), 16);
        let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
        assert!((mean(&half) - mean(&field)).abs() < 1e-4);
        assert_eq!(half[0], (0.0 + 1.0 + 8.0 + 9.0) / 4.0);
    }
}
