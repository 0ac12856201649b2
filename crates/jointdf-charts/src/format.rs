//! Numbers on charts: tick labels ([`fmt_tick`]) and compact labels ([`fmt_num`]).

fn superscript(k: i32) -> String {
    k.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// A tick label: `0`, plain decimals in `[1e-3, 1e4)`, powers of ten as `10ᵏ`, other
/// values as `m×10ᵏ`.
pub fn fmt_tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return "0".into();
    }
    let a = v.abs();
    let sign = if v < 0.0 { "−" } else { "" };
    let k = a.log10().floor() as i32;
    let m = a / 10f64.powi(k);
    if (1e-3..1e4).contains(&a) {
        let s = format!("{:.4}", a);
        let s = s.trim_end_matches('0').trim_end_matches('.');
        return format!("{sign}{s}");
    }
    if (m - 1.0).abs() < 1e-6 {
        format!("{sign}10{}", superscript(k))
    } else if (m - 10.0).abs() < 1e-5 {
        format!("{sign}10{}", superscript(k + 1))
    } else {
        let ms = format!("{m:.2}");
        let ms = ms.trim_end_matches('0').trim_end_matches('.');
        format!("{sign}{ms}×10{}", superscript(k))
    }
}

/// A compact number for labels and tables (4 significant digits).
pub fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        // 1.500e-4 -> 1.5e-4
        let s = format!("{v:.3e}");
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels() {
        assert_eq!(fmt_tick(0.0), "0");
        assert_eq!(fmt_tick(100.0), "100");
        assert_eq!(fmt_tick(1e5), "10⁵");
        assert_eq!(fmt_tick(-1e-4), "−10⁻⁴");
        assert_eq!(fmt_tick(2e5), "2×10⁵");
        assert_eq!(fmt_tick(0.25), "0.25");
        assert_eq!(fmt_num(1.23456), "1.235");
        assert_eq!(fmt_num(1234.6), "1235");
        assert_eq!(fmt_num(1e-4), "1e-4");
        assert_eq!(fmt_num(-2.5e7), "-2.5e7");
    }

    #[test]
    fn tick_label_edges() {
        assert_eq!(fmt_tick(f64::NAN), "0");
        assert_eq!(fmt_tick(1e-3), "0.001");
        assert_eq!(fmt_tick(9999.0), "9999");
        assert_eq!(fmt_tick(1e4), "10⁴");
        assert_eq!(fmt_tick(1e-12), "10⁻¹²");
        assert_eq!(fmt_tick(-2.5e-7), "−2.5×10⁻⁷");
        // 4 decimals inside the plain range.
        assert_eq!(fmt_tick(0.00125), "0.0013");
        assert_eq!(superscript(-1234567890), "⁻¹²³⁴⁵⁶⁷⁸⁹⁰");
    }

    #[test]
    fn compact_numbers_keep_4_significant_digits() {
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(f64::INFINITY), "inf");
        assert_eq!(fmt_num(0.5), "0.5");
        assert_eq!(fmt_num(-0.012345), "-0.01235");
        assert_eq!(fmt_num(12.0), "12");
        assert_eq!(fmt_num(99999.0), "99999");
        assert_eq!(fmt_num(1e5), "1e5");
        assert_eq!(fmt_num(1.5e-4), "1.5e-4");
        assert_eq!(fmt_num(1.23456e-9), "1.235e-9");
    }
}
