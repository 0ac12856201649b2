//! Colours: the categorical palette and dark-to-light sequences for ordered families.

use plotters::style::RGBColor;

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// Categorical palette (Tableau 10).
pub const PALETTE: [Rgb; 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

/// Colour `i` of `n` along a sequence from `dark` to `light` (ordered families of
/// curves: small amplitudes dark, large light).
pub fn shade(dark: Rgb, light: Rgb, i: usize, n: usize) -> Rgb {
    let t = if n <= 1 {
        0.0
    } else {
        i as f64 / (n - 1) as f64
    };
    let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * t).round() as u8;
    (
        mix(dark.0, light.0),
        mix(dark.1, light.1),
        mix(dark.2, light.2),
    )
}

/// Dark end of the blue sequence (with [`BLUE_LIGHT`], for [`shade`]).
pub const BLUE_DARK: Rgb = (8, 48, 107);
/// Light end of the blue sequence.
pub const BLUE_LIGHT: Rgb = (107, 174, 214);
/// Dark end of the red sequence (with [`RED_LIGHT`], for [`shade`]).
pub const RED_DARK: Rgb = (103, 0, 13);
/// Light end of the red sequence.
pub const RED_LIGHT: Rgb = (252, 146, 114);

/// A family of `n` curves: the categorical palette for up to 10, else a dark-to-light
/// sequence of blues.
pub(crate) fn family_color(i: usize, n: usize) -> Rgb {
    if n <= PALETTE.len() {
        PALETTE[i]
    } else {
        shade(BLUE_DARK, (120, 198, 121), i, n)
    }
}

pub(crate) fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shades_run_from_dark_to_light() {
        assert_eq!(shade(BLUE_DARK, BLUE_LIGHT, 0, 5), BLUE_DARK);
        assert_eq!(shade(BLUE_DARK, BLUE_LIGHT, 4, 5), BLUE_LIGHT);
        assert_eq!(shade(RED_DARK, RED_LIGHT, 0, 1), RED_DARK);
        assert_eq!(shade((0, 0, 0), (200, 100, 10), 1, 3), (100, 50, 5));
    }

    #[test]
    fn families_use_the_palette_up_to_ten() {
        assert_eq!(family_color(3, 10), PALETTE[3]);
        assert_eq!(family_color(0, 11), BLUE_DARK);
        assert_eq!(family_color(10, 11), (120, 198, 121));
    }
}
