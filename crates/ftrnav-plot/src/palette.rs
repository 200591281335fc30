//! The colours of per-controller series.

/// Colours for per-controller series: Tableau 10, reordered so that the
/// first entries stand out against black obstacles and the blue of mover
/// tracks. Cycles after ten.
const COLOURS: [(u8, u8, u8); 10] = [
    (214, 39, 40),   // red
    (44, 160, 44),   // green
    (255, 127, 14),  // orange
    (148, 103, 189), // purple
    (23, 190, 207),  // cyan
    (140, 86, 75),   // brown
    (227, 119, 194), // pink
    (188, 189, 34),  // olive
    (31, 119, 180),  // blue
    (127, 127, 127), // grey
];

/// The `i`-th series colour (RGB): distinct for the first ten, then
/// repeating.
pub fn palette(i: usize) -> (u8, u8, u8) {
    COLOURS[i % COLOURS.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_ten_colours_are_distinct_and_not_black_or_white() {
        for i in 0..10 {
            let c = palette(i);
            assert_ne!(c, (0, 0, 0));
            assert_ne!(c, (255, 255, 255));
            for j in 0..i {
                assert_ne!(palette(j), c);
            }
        }
        assert_eq!(palette(10), palette(0));
    }
}
