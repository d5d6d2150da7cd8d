//! A fast decimal-to-`f64` conversion for the recording reader's common case, equal to
//! `str::parse::<f64>` wherever it answers.
//!
//! [`parse`] takes a field's bytes and answers only when the whole field is the `Number`
//! production of std's grammar (`[+-]? (digits | digits '.' digits* | '.' digits)
//! ([eE] [+-]? digits)?`) with at most 19 significant digits and a decimal exponent
//! q in [-27, 55] of the significand w (value = w · 10^q, w < 10^19 exact). Anything else
//! (`inf`, `nan`, more digits, a wider exponent, other characters, an empty field) gives
//! `None`, and the caller parses the text with std as before.
//!
//! The conversion is the Eisel–Lemire algorithm (D. Lemire, "Number parsing at a gigabyte
//! per second", Software: Practice and Experience 51(8), 2021, doi:10.1002/spe.2984; the
//! same algorithm std's `dec2flt` uses): w, normalised to 64 bits, is multiplied by a
//! 128-bit truncation of 5^q; for q in [-27, 55] that truncation is exact enough for the
//! product's top bits to give the correctly rounded binary64 (Lemire's Section 8), with
//! the halfway cases of q in [-4, 23] rounded to even. The table of 5^q is computed at
//! compile time: 5^q itself for q ≥ 0 (it fits in 128 bits up to q = 55), and
//! ⌊2^(z+127) / 5^-q⌋ + 1 with 2^z the least power of two at least 5^-q for q < 0.
//! Where the product's low word leaves any doubt (all ones), `None` sends the field to
//! std too, so every answer is std's. The tests compare both on the 63 MB recording's
//! fields, on listed edge cases and on a proptest of number strings.

/// The smallest decimal exponent of the table.
const SMALLEST_Q: i32 = -27;
/// The largest decimal exponent of the table.
const LARGEST_Q: i32 = 55;

/// (high, low) 64-bit words of the 128-bit truncation of 5^q for q in
/// [`SMALLEST_Q`, `LARGEST_Q`], normalised so the high word's top bit is set.
const POWERS_OF_FIVE: [(u64, u64); (LARGEST_Q - SMALLEST_Q + 1) as usize] = power_table();

/// The table of [`POWERS_OF_FIVE`] (module docs).
const fn power_table() -> [(u64, u64); (LARGEST_Q - SMALLEST_Q + 1) as usize] {
    let mut table = [(0u64, 0u64); (LARGEST_Q - SMALLEST_Q + 1) as usize];
    let mut q = SMALLEST_Q;
    while q <= LARGEST_Q {
        let c: u128 = if q >= 0 {
            let mut p: u128 = 1;
            let mut k = 0;
            while k < q {
                p *= 5;
                k += 1;
            }
            p << p.leading_zeros()
        } else {
            // d = 5^-q < 2^63 for -q <= 27.
            let mut d: u128 = 1;
            let mut k = 0;
            while k < -q {
                d *= 5;
                k += 1;
            }
            let z = 128 - (d - 1).leading_zeros(); // 2^z >= d > 2^(z-1)
                                                   // floor(2^(z+127) / d) by long division, one bit of the dividend at a time;
                                                   // the quotient lies in [2^127, 2^128).
            let bits = z + 127;
            let mut remainder: u128 = 0;
            let mut quotient: u128 = 0;
            let mut i = bits as i32;
            while i >= 0 {
                remainder = (remainder << 1) | (i as u32 == bits) as u128;
                quotient <<= 1;
                if remainder >= d {
                    remainder -= d;
                    quotient |= 1;
                }
                i -= 1;
            }
            quotient + 1
        };
        table[(q - SMALLEST_Q) as usize] = ((c >> 64) as u64, c as u64);
        q += 1;
    }
    table
}

/// The value of `field` if it is a plain decimal number in the fast domain (module docs),
/// else `None`. `Some(v)` is exactly `std::str::from_utf8(field)?.parse::<f64>()`.
#[inline]
pub(crate) fn parse(field: &[u8]) -> Option<f64> {
    match parse_prefix(field) {
        Some((value, used)) if used == field.len() => Some(value),
        _ => None,
    }
}

/// The number at the start of `text` and its length in bytes, if a number of the fast
/// domain starts there (module docs): the longest prefix of the `Number` production, whose
/// value [`parse`] gives for that prefix alone. `None` also when an exponent mark is not
/// followed by digits, or by more than four of them. The caller checks what follows (a
/// delimiter, a line end).
#[inline]
pub(crate) fn parse_prefix(text: &[u8]) -> Option<(f64, usize)> {
    let mut i = 0;
    let negative = match text.first() {
        Some(b'-') => {
            i = 1;
            true
        }
        Some(b'+') => {
            i = 1;
            false
        }
        _ => false,
    };
    let mantissa_start = i;
    let mut w: u64 = 0;
    // The integer digits, then those of the fraction (w wraps past 19 digits; such a
    // number is refused below unless the extra digits are leading zeros).
    let integer_end = digits(text, i, &mut w);
    let mut digit_count = integer_end - i;
    i = integer_end;
    let mut fraction = 0usize;
    if text.get(i) == Some(&b'.') {
        let fraction_end = digits(text, i + 1, &mut w);
        fraction = fraction_end - (i + 1);
        digit_count += fraction;
        i = fraction_end;
    }
    if digit_count == 0 {
        return None;
    }
    if digit_count > 19 {
        // Leading zeros (and the point among them) carry no digit of w.
        let zeros = text[mantissa_start..i]
            .iter()
            .take_while(|&&b| b == b'0' || b == b'.')
            .filter(|&&b| b == b'0')
            .count();
        if digit_count - zeros > 19 {
            return None;
        }
    }
    let mut exponent: i64 = 0;
    if let Some(b'e' | b'E') = text.get(i) {
        i += 1;
        let negative_exponent = match text.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let start = i;
        while let Some(&b) = text.get(i) {
            let d = b.wrapping_sub(b'0');
            if d > 9 || i - start >= 4 {
                break;
            }
            exponent = exponent * 10 + i64::from(d);
            i += 1;
        }
        // No exponent digits, or more than four of them: std's business.
        if i == start || text.get(i).is_some_and(u8::is_ascii_digit) {
            return None;
        }
        if negative_exponent {
            exponent = -exponent;
        }
    }
    let magnitude = if w == 0 {
        0.0
    } else {
        let q = i32::try_from(exponent - fraction as i64).ok()?;
        eisel_lemire(w, q)?
    };
    Some((if negative { -magnitude } else { magnitude }, i))
}

/// Reads the decimal digits of `text` from `i` into `w` (w·10 + d each, wrapping), eight at
/// a time while eight are there (Lemire's SWAR conversion, as in std's `dec2flt`); returns
/// the end of the digits.
#[inline]
fn digits(text: &[u8], mut i: usize, w: &mut u64) -> usize {
    while let Some(eight) = text.get(i..i + 8) {
        let mut word = [0u8; 8];
        word.copy_from_slice(eight);
        let v = u64::from_le_bytes(word);
        if !is_eight_digits(v) {
            break;
        }
        *w = w.wrapping_mul(100_000_000).wrapping_add(eight_digits(v));
        i += 8;
    }
    while let Some(&b) = text.get(i) {
        let d = b.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *w = w.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    i
}

/// Whether the 8 bytes of `v` (little-endian) are all ASCII digits: no byte below `0`
/// (the subtraction sets its top bit) and none above `9` (the addition does).
#[inline]
fn is_eight_digits(v: u64) -> bool {
    let a = v.wrapping_add(0x4646_4646_4646_4646);
    let b = v.wrapping_sub(0x3030_3030_3030_3030);
    (a | b) & 0x8080_8080_8080_8080 == 0
}

/// The number written by 8 ASCII digits (the first in the lowest byte): pairs, then
/// quadruples, then the whole, by multiplications (Lemire; Mula).
#[inline]
fn eight_digits(mut v: u64) -> u64 {
    const MASK: u64 = 0x0000_00FF_0000_00FF;
    const MUL1: u64 = 0x000F_4240_0000_0064;
    const MUL2: u64 = 0x0000_2710_0000_0001;
    v -= 0x3030_3030_3030_3030;
    v = (v * 10) + (v >> 8);
    let v1 = (v & MASK).wrapping_mul(MUL1);
    let v2 = ((v >> 16) & MASK).wrapping_mul(MUL2);
    u64::from((v1.wrapping_add(v2) >> 32) as u32)
}

/// w · 10^q correctly rounded to binary64 (w > 0), for q in the table's range; `None`
/// outside it or when the truncated product leaves the rounding in doubt.
#[inline]
fn eisel_lemire(w: u64, q: i32) -> Option<f64> {
    const MANTISSA_BITS: i32 = 52;
    if !(SMALLEST_Q..=LARGEST_Q).contains(&q) {
        return None;
    }
    let lz = w.leading_zeros();
    let w = w << lz;
    let (high5, low5) = POWERS_OF_FIVE[(q - SMALLEST_Q) as usize];
    let first = u128::from(w) * u128::from(high5);
    let (mut low, mut high) = (first as u64, (first >> 64) as u64);
    // 55 bits are needed (52 + the implicit bit + a rounding bit + the upper bit); when
    // the bits below them are all ones, the low word of 5^q may carry into them.
    const MASK: u64 = u64::MAX >> (MANTISSA_BITS + 3);
    if high & MASK == MASK {
        let second_high = ((u128::from(w) * u128::from(low5)) >> 64) as u64;
        low = low.wrapping_add(second_high);
        if second_high > low {
            high += 1;
        }
    }
    if low == u64::MAX {
        return None;
    }
    let upper = (high >> 63) as i32;
    let shift = upper + 64 - MANTISSA_BITS - 3;
    let mut mantissa = high >> shift;
    // floor(log2(10^q)) + 63 (Lemire's power), biased.
    let mut power2 = ((q * (152_170 + 65_536)) >> 16) + 63 + upper - lz as i32 + 1023;
    if power2 <= 0 {
        return None; // subnormal: std's business (not reached for q >= -27)
    }
    // An exact halfway case rounds to even.
    if low <= 1 && (-4..=23).contains(&q) && mantissa & 3 == 1 && (mantissa << shift) == high {
        mantissa &= !1;
    }
    mantissa += mantissa & 1;
    mantissa >>= 1;
    if mantissa >= 2u64 << MANTISSA_BITS {
        mantissa = 1u64 << MANTISSA_BITS;
        power2 += 1;
    }
    mantissa &= !(1u64 << MANTISSA_BITS);
    if power2 >= 0x7FF {
        return None; // not reached for q <= 55 and w < 10^19
    }
    Some(f64::from_bits(
        mantissa | ((power2 as u64) << MANTISSA_BITS),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// std's answer for the same bytes, when std parses them.
    fn std_parse(field: &[u8]) -> Option<f64> {
        std::str::from_utf8(field).ok()?.parse::<f64>().ok()
    }

    /// Whenever the fast parser answers, std answers the same bits.
    fn agrees(text: &str) {
        if let Some(fast) = parse(text.as_bytes()) {
            let reference = std_parse(text.as_bytes());
            assert_eq!(
                reference.map(f64::to_bits),
                Some(fast.to_bits()),
                "{text:?}: fast {fast:e}, std {reference:?}"
            );
        }
    }

    #[test]
    fn the_table_is_five_to_the_q() {
        // q >= 0: 5^q shifted, exactly (5^27 < 2^63 checked by u128 arithmetic).
        let mut p: u128 = 1;
        for q in 0..=LARGEST_Q {
            let (h, l) = POWERS_OF_FIVE[(q - SMALLEST_Q) as usize];
            let c = (u128::from(h) << 64) | u128::from(l);
            assert_eq!(c, p << p.leading_zeros(), "q = {q}");
            if q < LARGEST_Q {
                p *= 5;
            }
        }
        // q < 0: c · 5^-q lies just above 2^(z+127), within 5^-q (c = floor + 1), checked
        // in 64-bit limbs: c · d = 2^(z+127) + r with 0 < r <= d.
        for k in 1..=-SMALLEST_Q {
            let d = 5u128.pow(k as u32);
            let (h, l) = POWERS_OF_FIVE[(-k - SMALLEST_Q) as usize];
            assert!(h >> 63 == 1, "normalised");
            let z = 128 - (d - 1).leading_zeros();
            // c·d as a 256-bit number in 64-bit limbs (d < 2^64).
            let d64 = d as u64;
            let lo = u128::from(l) * u128::from(d64);
            let hi = u128::from(h) * u128::from(d64) + (lo >> 64);
            let product = [lo as u64, hi as u64, (hi >> 64) as u64, 0];
            // 2^(z+127) in limbs.
            let mut power = [0u64; 4];
            let bit = (z + 127) as usize;
            power[bit / 64] = 1u64 << (bit % 64);
            // product - power = r, with 0 < r <= d.
            let mut diff = [0u64; 4];
            let mut borrow = 0u64;
            for i in 0..4 {
                let (a, b1) = product[i].overflowing_sub(power[i]);
                let (a, b2) = a.overflowing_sub(borrow);
                diff[i] = a;
                borrow = u64::from(b1 || b2);
            }
            assert_eq!(borrow, 0, "q = -{k}: c·d below 2^(z+127)");
            assert!(
                diff[1] == 0 && diff[2] == 0 && diff[3] == 0 && diff[0] > 0 && diff[0] <= d64,
                "q = -{k}: remainder {diff:?}"
            );
        }
    }

    #[test]
    fn listed_cases_equal_std_or_go_to_std() {
        let answered = [
            "0",
            "0.0",
            "-0.0",
            "+0",
            "1",
            "-1",
            "1.",
            ".5",
            "-.5",
            "0.001",
            "362.999",
            "0.010949524822101465",
            "-0.0002233156011992233",
            "8.211764705882353e-6",
            "-14.280861771289288",
            "1e22",
            "1e23",
            "1E-5",
            "1e+5",
            "9007199254740993",
            "9007199254740992.5",
            "9007199254740993.0000",
            "1.7976931348623157e30",
            "2.2250738585072014e-8",
            "0.1",
            "0.2",
            "0.3",
            "123456789012345678.9",
            "1234567890123456789",
            "00000000000000000000000000001.5",
            "0.000000000000000000000000000015",
            "5e-27",
            "5e55",
            "9999999999999999999e36",
            "4.9406564584124654e-10",
            "1.00000000000000011102230246251565404236316680908203125",
            "1.0000000000000001110223024625156540",
            "0.30000000000000004",
            "7.038531e-26",
        ];
        for text in answered {
            agrees(text);
        }
        // Each of these is answered (not sent to std), so the equality above was checked.
        for text in ["0.010949524822101465", "1e23", "0.3", "-.5", "1.", "+0"] {
            assert!(parse(text.as_bytes()).is_some(), "{text}");
        }
        let refused = [
            "",
            "-",
            "+",
            ".",
            "e5",
            "1e",
            "1e+",
            "1e-",
            "1.5.",
            "1,5",
            " 1",
            "1 ",
            "inf",
            "-inf",
            "nan",
            "NaN",
            "infinity",
            "0x10",
            "1_000",
            "1e00001",
            "1e99999",
            "12345678901234567890", // 20 significant digits
            "1e-28",
            "1e56",
            "١",
            "1d",
            "--1",
            "+-1",
            "1e5e5",
        ];
        for text in refused {
            assert!(
                parse(text.as_bytes()).is_none(),
                "{text:?} should go to std"
            );
        }
    }

    #[test]
    fn eight_digits_at_a_time() {
        for text in ["00000000", "12345678", "99999999", "10000001", "09876543"] {
            let v = u64::from_le_bytes(text.as_bytes().try_into().expect("8 bytes"));
            assert!(is_eight_digits(v), "{text}");
            assert_eq!(
                eight_digits(v),
                text.parse::<u64>().expect("digits"),
                "{text}"
            );
        }
        // Every byte value in every position breaks the run unless it is a digit.
        for position in 0..8 {
            for byte in 0..=255u8 {
                let mut word = *b"12345678";
                word[position] = byte;
                assert_eq!(
                    is_eight_digits(u64::from_le_bytes(word)),
                    byte.is_ascii_digit(),
                    "{byte:#x} at {position}"
                );
            }
        }
    }

    #[test]
    fn a_prefix_is_the_number_before_a_delimiter() {
        let cases: [(&str, Option<(f64, usize)>); 8] = [
            ("0.5,1", Some((0.5, 3))),
            ("-14.280861771289288\n", Some((-14.280861771289288, 19))),
            ("1e5x", Some((1e5, 3))),
            ("12 ", Some((12.0, 2))),
            ("1e,", None),
            ("1e12345,", None),
            (",1", None),
            ("0.010949524822101465,0.0", Some((0.010949524822101465, 20))),
        ];
        for (text, expected) in cases {
            assert_eq!(parse_prefix(text.as_bytes()), expected, "{text:?}");
        }
    }

    #[test]
    fn halfway_cases_round_to_even_like_std() {
        // 2^53 + 1 and neighbours (exact ties between two doubles), and ties near 1.
        for text in [
            "9007199254740993",
            "9007199254740995",
            "9007199254740997",
            "18014398509481986",
            "18014398509481990",
            "4503599627370496.5",
            "4503599627370497.5",
            "2.5e15",
        ] {
            agrees(text);
            assert!(parse(text.as_bytes()).is_some(), "{text}");
        }
        // A tie written with more than 19 digits goes to std.
        assert!(parse(b"1.00000000000000011102230246251565").is_none());
    }

    /// Every comma-separated field of the file named by `DEC_PARSE_FILE` (the 63 MB
    /// recording of docs/performance.md: `DEC_PARSE_FILE=rec.csv cargo test -p dec-signal
    /// --lib -- --ignored every_field`): the fast parser, wherever it answers, gives std's
    /// bits, and answers nearly every field.
    #[test]
    #[ignore = "needs a recording file in DEC_PARSE_FILE"]
    fn every_field_of_a_recording_file_equals_std() {
        let Ok(path) = std::env::var("DEC_PARSE_FILE") else {
            return;
        };
        let text = std::fs::read_to_string(&path).expect("a readable text file");
        let (mut answered, mut fields) = (0usize, 0usize);
        for line in text.lines().skip(1) {
            for field in line.split(',') {
                fields += 1;
                if let Some(fast) = parse(field.as_bytes()) {
                    answered += 1;
                    assert_eq!(
                        std_parse(field.as_bytes()).map(f64::to_bits),
                        Some(fast.to_bits()),
                        "{field:?}"
                    );
                }
            }
        }
        eprintln!("{path}: {answered} of {fields} fields answered, all equal to std");
        assert!(answered * 100 >= fields * 99, "{answered} of {fields}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]

        /// Random mantissas and exponents, written in several forms: the fast parser
        /// answers std's bits whenever it answers.
        #[test]
        fn random_numbers_equal_std(
            w in any::<u64>(),
            digits in 1usize..20,
            point in 0usize..21,
            exponent in -40i32..70,
            form in 0u8..6,
            negative in any::<bool>(),
        ) {
            let mantissa = (w % 10u64.pow(digits.min(19) as u32)).to_string();
            let mantissa = format!("{mantissa:0>digits$}");
            let point = point.min(mantissa.len());
            let (int, frac) = mantissa.split_at(point);
            let sign = if negative { "-" } else { "" };
            let text = match form {
                0 => format!("{sign}{int}.{frac}"),
                1 => format!("{sign}{int}.{frac}e{exponent}"),
                2 => format!("{sign}{mantissa}e{exponent}"),
                3 => format!("{sign}{int}.{frac}E+{}", exponent.abs()),
                4 => format!("{sign}.{mantissa}e{exponent}"),
                _ => format!("{sign}{mantissa}"),
            };
            agrees(&text);
        }

        /// Every f64's shortest form (what the recorders write) is answered when in the
        /// fast domain and equals std's parse, which gives the f64 back.
        #[test]
        fn shortest_forms_round_trip(bits in any::<u64>()) {
            let v = f64::from_bits(bits);
            prop_assume!(v.is_finite());
            for text in [format!("{v}"), format!("{v:e}"), format!("{v:?}")] {
                agrees(&text);
                if let Some(fast) = parse(text.as_bytes()) {
                    prop_assert_eq!(fast.to_bits(), v.to_bits());
                }
            }
        }

        /// Values of recording-like magnitudes (|v| from 1e-9 to 1e6) in their shortest
        /// forms: all answered, all std's.
        #[test]
        fn recording_magnitudes_are_answered(
            mantissa in 1.0f64..10.0,
            exponent in -9i32..7,
            negative in any::<bool>(),
        ) {
            let v = mantissa * 10f64.powi(exponent) * if negative { -1.0 } else { 1.0 };
            for text in [format!("{v}"), format!("{v:e}")] {
                let fast = parse(text.as_bytes());
                prop_assert!(fast.is_some(), "{} not answered", text);
                agrees(&text);
            }
        }

        /// Arbitrary short strings of number characters: equal to std whenever answered.
        #[test]
        fn arbitrary_number_text(text in "[-+0-9.eE]{0,24}") {
            agrees(&text);
        }
    }
}
