//! The streaming reader against [`Recording::read`] of the whole text (what the CLI falls
//! back to): wherever the stream answers, it answers the same recording, at every block
//! size, and it answers every plain file.

use super::*;
use crate::lab_format::{DecimalMark, Delimiter, TimeUnit};
use proptest::prelude::*;

/// A reader that hands out at most `step` bytes a call (a pipe's short reads).
struct Trickle<'a> {
    bytes: &'a [u8],
    step: usize,
}

impl Read for Trickle<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = buf.len().min(self.step).min(self.bytes.len());
        buf[..n].copy_from_slice(&self.bytes[..n]);
        self.bytes = &self.bytes[n..];
        Ok(n)
    }
}

/// What the CLI's text route gives for `text` (the byte-order mark dropped by the text
/// reader).
fn whole(
    text: &str,
    columns: &ColumnNames,
    options: &ReadOptions,
    gaps: GapPolicy,
) -> Result<Recording, crate::SignalError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    Recording::read(text, columns, options, gaps)
}

/// The stream's answer for `text` at `block` bytes, reads of `step` bytes.
fn stream(
    text: &str,
    block: usize,
    step: usize,
    columns: &ColumnNames,
    options: &ReadOptions,
    gaps: GapPolicy,
) -> Option<Recording> {
    let mut source = Trickle {
        bytes: text.as_bytes(),
        step,
    };
    read_stream_with(&mut source, u64::MAX, block, columns, options, gaps)
}

/// Checks that every stream answer for `text` is the whole-text reader's; returns whether
/// the stream answered (the same at every block size and read size).
fn agrees(text: &str, columns: &ColumnNames, options: &ReadOptions, gaps: GapPolicy) -> bool {
    let reference = whole(text, columns, options, gaps);
    let mut answered = None;
    for block in [1, 7, 16, 64, 1000, BLOCK] {
        for step in [1, 3, 4096, usize::MAX] {
            let got = stream(text, block, step, columns, options, gaps);
            if let Some(recording) = &got {
                assert_eq!(
                    Ok(recording),
                    reference.as_ref(),
                    "{text:?} block {block} step {step}"
                );
            }
            match answered {
                None => answered = Some(got.is_some()),
                Some(a) => assert_eq!(a, got.is_some(), "{text:?} block {block} step {step}"),
            }
        }
        // Read by offset, split in two at every size (`split_min` 0) and never.
        let bytes = text.as_bytes();
        for split_min in [0, u64::MAX] {
            let got = read_at_with(
                bytes,
                bytes.len() as u64,
                u64::MAX,
                block,
                split_min,
                columns,
                options,
                gaps,
            );
            if let Some(recording) = &got {
                assert_eq!(
                    Ok(recording),
                    reference.as_ref(),
                    "{text:?} block {block} split {split_min}"
                );
            }
            assert_eq!(
                answered,
                Some(got.is_some()),
                "{text:?} block {block} split {split_min}"
            );
        }
    }
    answered.unwrap_or(false)
}

#[test]
fn listed_texts_are_streamed_as_read_or_left_to_the_reader() {
    let cols = ColumnNames::default();
    let d = ReadOptions::default();
    // (text, whether the stream answers it when gaps are refused, when interpolated).
    let texts = [
        ("t,tilt,sway\n0,1,2\n1,3,4\n", true, true),
        ("t,tilt,sway\r\n0,1,2\r\n1,3,4\r\n", true, true),
        ("t,tilt,sway\n0,1,2\n1,3,4", true, true),
        (" t , tilt ,sway\n 0 , 1 ,\t2 \n1,3,4\n", true, true),
        ("x,sway,y,tilt,t,z\n9,2,9,1,0,9\n9,4,9,3,1,9\n", true, true),
        ("t,tilt,sway\n0,1,2\n1,NaN,4\n2,5,6\n", false, true),
        ("t,tilt,sway\n0,1,2\n1,,4\n2,5,6\n", false, true),
        ("t,tilt,sway\n0,1,2\n1,inf,4\n", false, false),
        ("t,tilt,sway\n0,1,2\n1,1e400,4\n", false, false),
        ("t,tilt,sway\n0,1,2\nnan,1,4\n", false, false),
        ("t,tilt,sway\n0,1,2\n0,1,2\n", false, false),
        ("t,tilt,sway\n0,1,2\n1,x,2\n", false, false),
        ("t,tilt,sway\n0,1,2\n1,1\n", false, false),
        ("t,tilt,sway\n0,1,2\n1,1,2,3\n", false, false),
        ("t,tilt,sway\n0,1,2\n\n1,3,4\n", false, false),
        ("# comment\nt,tilt,sway\n0,1,2\n1,3,4\n", false, false),
        ("t,tilt,sway\n0,1,2\n# comment\n1,3,4\n", false, false),
        ("t,tilt,sway\n\"0\",1,2\n1,3,4\n", false, false),
        ("t,tilt,sway\r0,1,2\r1,3,4\r", false, false),
        ("t,tilt,sway\n0,1,2\n1,3,4\r5\n", false, false),
        ("t,tilt,sway\n0,1,2\n1,3,4\r", false, false),
        ("\u{feff}t,tilt,sway\n0,1,2\n1,3,4\n", true, true),
        ("t,tilt,sway\n0,1,2\n1,3,\u{e9}\n", false, false),
        ("t,tilt,sway\n0,1,2\n1,3,\u{a0}4\u{a0}\n", true, true),
        ("t,tilt,sway\n0,+1.5e-3,.5\n1e-3,-0,1.\n", true, true),
        (
            "t,tilt,sway\n0,1e-30,12345678901234567890123\n1,2,3\n",
            true,
            true,
        ),
        ("t,tilt\n0,1\n1,2\n", false, false),
        ("t;tilt;sway\n0;1;2\n1;3;4\n", false, false),
        ("t,tilt,sway\n", false, false),
        ("t,tilt,sway\n0,1,2\n", false, false),
        ("", false, false),
    ];
    for (text, refused, interpolated) in texts {
        for (gaps, answered) in [
            (GapPolicy::Refuse, refused),
            (GapPolicy::Interpolate, interpolated),
        ] {
            assert_eq!(agrees(text, &cols, &d, gaps), answered, "{text:?} {gaps:?}");
        }
    }
}

#[test]
fn options_skip_lines_units_rate_and_positions_are_the_readers() {
    let body = "time[ms],x,tilt,sway\n0,9,0.5,1\n10,9,1.5,0\n20,9,-2.25,0.125\n30,9,1,1\n";
    let with_meta = format!("subject: 7\ndate: 2026-12-24\n{body}");
    let named = |t: &str, a: &str, b: &str| ColumnNames {
        time: t.into(),
        tilt: a.into(),
        sway: b.into(),
    };
    let cases: Vec<(String, ColumnNames, ReadOptions, bool)> = vec![
        (
            with_meta.clone(),
            named("time", "tilt", "sway"),
            ReadOptions {
                skip_lines: 2,
                ..ReadOptions::default()
            },
            true,
        ),
        (
            body.to_string(),
            named("time", "tilt", "sway"),
            ReadOptions {
                time_unit: Some(TimeUnit::Ms),
                ..ReadOptions::default()
            },
            true,
        ),
        (
            body.to_string(),
            named("", "tilt", "sway"),
            ReadOptions {
                rate: Some(100.0),
                ..ReadOptions::default()
            },
            true,
        ),
        (
            body.to_string(),
            named("time", "tilt", "sway"),
            ReadOptions {
                rate: Some(50.0),
                ..ReadOptions::default()
            },
            true,
        ),
        (
            body.to_string(),
            named("1", "3", "4"),
            ReadOptions::default(),
            true,
        ),
        (
            body.to_string(),
            named("time", "tilt", "sway"),
            ReadOptions {
                delimiter: Delimiter::Comma,
                ..ReadOptions::default()
            },
            true,
        ),
        // Not the line splitter's: the reader decides.
        (
            body.replace(',', ";"),
            named("time", "tilt", "sway"),
            ReadOptions::default(),
            false,
        ),
        (
            body.replace(',', ";").replace('.', ","),
            named("time", "tilt", "sway"),
            ReadOptions {
                decimal: DecimalMark::Comma,
                ..ReadOptions::default()
            },
            false,
        ),
        (
            "0,0.5,1\n0.01,1.5,0\n0.02,-2.25,0.125\n".to_string(),
            named("1", "2", "3"),
            ReadOptions::default(),
            false,
        ),
        (
            with_meta.clone(),
            named("time", "tilt", "sway"),
            ReadOptions {
                skip_lines: 9,
                ..ReadOptions::default()
            },
            false,
        ),
        (
            body.to_string(),
            named("time", "tilt", "nope"),
            ReadOptions::default(),
            false,
        ),
        (
            body.to_string(),
            named("time", "", "sway"),
            ReadOptions::default(),
            false,
        ),
    ];
    for (text, columns, options, answered) in cases {
        for gaps in [GapPolicy::Refuse, GapPolicy::Interpolate] {
            assert_eq!(
                agrees(&text, &columns, &options, gaps),
                answered,
                "{text:?} {columns:?} {options:?}"
            );
        }
    }
}

/// A longer file than the plan's first lines: the delimiter sniffed from lines 1-10 and a
/// row past them that is not plain (the reader's csv route then reads it).
#[test]
fn the_plan_is_the_whole_texts() {
    let cols = ColumnNames::default();
    let d = ReadOptions::default();
    let mut text = String::from("t,tilt,sway\n");
    for i in 0..2000 {
        text.push_str(&format!(
            "{},{},{}\n",
            i,
            0.001 * i as f64,
            (i as f64).sin()
        ));
    }
    assert!(agrees(&text, &cols, &d, GapPolicy::Refuse));
    // Metadata lines before the header, some the sniffer skips.
    let meta = format!("# made by a lab\n\n# more\n{text}");
    assert!(!agrees(&meta, &cols, &d, GapPolicy::Refuse));
    // A quote far into the file: the csv crate's route.
    let quoted = format!("{text}2000,\"1\",2\n");
    assert!(!agrees(&quoted, &cols, &d, GapPolicy::Refuse));
    // Invalid UTF-8 far into the file: the text reader refuses it, so the stream does not
    // answer.
    let mut bytes = text.clone().into_bytes();
    bytes.extend_from_slice(b"2000,1,\xff\n");
    let mut source = Trickle {
        bytes: &bytes,
        step: usize::MAX,
    };
    assert!(read_stream_with(&mut source, u64::MAX, 64, &cols, &d, GapPolicy::Refuse).is_none());
    // Past the size limit: not answered (the text reader refuses the file).
    let mut source = Trickle {
        bytes: text.as_bytes(),
        step: usize::MAX,
    };
    let limit = text.len() as u64 - 1;
    assert!(read_stream_with(&mut source, limit, 64, &cols, &d, GapPolicy::Refuse).is_none());
    let mut source = Trickle {
        bytes: text.as_bytes(),
        step: usize::MAX,
    };
    let limit = text.len() as u64;
    assert!(read_stream_with(&mut source, limit, 64, &cols, &d, GapPolicy::Refuse).is_some());
}

/// The split reader on a long text: the second half starts at a line start near the
/// middle, its rows follow the first half's with their file lines, a time that steps back
/// across the cut is refused as it is within a half, and a source shorter than its stated
/// size (a file cut while it is read) is not answered.
#[test]
fn the_split_reader_joins_its_halves() {
    let cols = ColumnNames::default();
    let d = ReadOptions::default();
    let mut text = String::from("t,tilt,sway\n");
    for i in 0..3000 {
        text.push_str(&format!("{},{},{}\n", 0.01 * i as f64, i, -(i as f64)));
    }
    let bytes = text.as_bytes();
    let size = bytes.len() as u64;
    let at = split_point(bytes, 12, size, 0).expect("a line end near the middle");
    assert_eq!(bytes[at as usize - 1], b'\n');
    assert!(
        (at as i64 - (12 + (size as i64 - 12) / 2)).abs() < 40,
        "{at}"
    );
    let reference = Recording::read(&text, &cols, &d, GapPolicy::Refuse).expect("plain");
    for block in [64, 4096, BLOCK] {
        let split = read_at_with(
            bytes,
            size,
            u64::MAX,
            block,
            0,
            &cols,
            &d,
            GapPolicy::Refuse,
        );
        assert_eq!(split.as_ref(), Some(&reference), "block {block}");
    }
    assert!(split_point(bytes, 12, size, size).is_none());
    // A time that steps back at the row after the cut.
    let cut = at as usize;
    let mut back = text[..cut].to_string();
    let next_line_end = cut + text[cut..].find('\n').expect("a line");
    back.push_str("0,1,2");
    back.push_str(&text[next_line_end..]);
    let back_bytes = back.as_bytes();
    assert_eq!(split_point(back_bytes, 12, back.len() as u64, 0), Some(at));
    assert!(Recording::read(&back, &cols, &d, GapPolicy::Refuse).is_err());
    let split = read_at_with(
        back_bytes,
        back.len() as u64,
        u64::MAX,
        4096,
        0,
        &cols,
        &d,
        GapPolicy::Refuse,
    );
    assert!(split.is_none());
    // Cut short: stated one line longer than the bytes there are.
    let short = read_at_with(
        bytes,
        size + 20,
        u64::MAX,
        4096,
        0,
        &cols,
        &d,
        GapPolicy::Refuse,
    );
    assert!(short.is_none());
}

/// A field of a random plain row.
fn field() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (-1e3f64..1e3).prop_map(|v| format!("{v}")),
        2 => any::<f64>().prop_map(|v| format!("{v:e}")),
        1 => (-1e-6f64..1e-6).prop_map(|v| format!("{v}")),
        1 => Just(String::new()),
        1 => Just("NaN".to_string()),
        1 => Just(" 1 ".to_string()),
        1 => Just("\u{a0}2".to_string()),
        1 => Just("z".to_string()),
        1 => Just("1e400".to_string()),
        1 => Just("12345678901234567890.5".to_string()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Random plain files (extra columns around the three, numbers in several forms,
    /// gaps, junk, `\r\n` ends, a missing last line end, ragged rows): the stream answers
    /// the reader's recording whenever it answers.
    #[test]
    fn random_files_are_streamed_as_read(
        rows in proptest::collection::vec(proptest::collection::vec(field(), 5), 0..40),
        order in 0usize..6,
        crlf in any::<bool>(),
        final_end in any::<bool>(),
        increasing in any::<bool>(),
        ragged in proptest::option::of(0usize..40),
    ) {
        let names: [&str; 5] = match order {
            0 => ["t", "tilt", "sway", "a", "b"],
            1 => ["a", "t", "b", "sway", "tilt"],
            2 => ["sway", "a", "tilt", "b", "t"],
            3 => ["a", "b", "t", "tilt", "sway"],
            4 => ["tilt", "sway", "t", "a", "b"],
            _ => ["b", "sway", "a", "t", "tilt"],
        };
        let end = if crlf { "\r\n" } else { "\n" };
        let mut text = names.join(",");
        let time_at = names.iter().position(|n| *n == "t").unwrap_or(0);
        for (i, row) in rows.iter().enumerate() {
            text.push_str(end);
            let mut fields = row.clone();
            if increasing {
                fields[time_at] = format!("{}", 0.001 * i as f64);
            }
            if ragged == Some(i) {
                fields.pop();
            }
            text.push_str(&fields.join(","));
        }
        if final_end {
            text.push_str(end);
        }
        for gaps in [GapPolicy::Refuse, GapPolicy::Interpolate] {
            agrees(&text, &ColumnNames::default(), &ReadOptions::default(), gaps);
        }
    }
}
