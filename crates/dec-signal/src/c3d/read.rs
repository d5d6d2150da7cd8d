//! Reading a C3D file's bytes into a [`Recording`]: the header and parameter section
//! checked here, the rest parsed by `c3dio`, then the channels and markers asked for
//! picked by label.

use c3dio::C3d;

use super::sway::{com_angle, com_point, sway_angle};
use super::{C3dError, C3dRequest, SwaySource};
use crate::lab_format::{C3dSource, Layout, TimeSource};
use crate::measured_request::Units;
use crate::recording::{GapPolicy, Recording};

/// The second byte of every C3D file (its first is the parameter section's block).
pub const C3D_SIGNATURE: u8 = 0x50;

/// The most markers a file may declare.
pub const MAX_C3D_MARKERS: usize = 10_000;

/// The most analog samples per marker frame (channels × samples per channel) a file may
/// declare.
pub const MAX_C3D_ANALOG_CHANNELS: usize = 10_000;

/// How many labels a refusal lists.
const LABELS_LISTED: usize = 40;

/// The byte order of the file's integers (the processor byte of the parameter section).
#[derive(Clone, Copy)]
enum Order {
    Little,
    Big,
}

impl Order {
    fn u16(self, b: [u8; 2]) -> u16 {
        match self {
            Self::Little => u16::from_le_bytes(b),
            Self::Big => u16::from_be_bytes(b),
        }
    }
}

/// What the header and parameter section say about the data's size.
struct Header {
    markers: usize,
}

fn corrupt(why: impl Into<String>) -> C3dError {
    C3dError::Corrupt(why.into())
}

/// Two bytes at `at` of `bytes` as a u16, or a corruption error.
fn word(bytes: &[u8], at: usize, order: Order) -> Result<u16, C3dError> {
    match bytes.get(at..at + 2) {
        Some(&[a, b]) => Ok(order.u16([a, b])),
        _ => Err(corrupt(format!(
            "the parameter section ends inside a record (byte {at})"
        ))),
    }
}

/// Checks what `c3dio` would index or allocate from: the signature, the block pointers
/// against the file's length, the counts against their caps and the data's size, and a
/// walk of the parameter section (the walk `c3dio` makes) with every record inside it.
fn check_header(bytes: &[u8]) -> Result<Header, C3dError> {
    let len = bytes.len();
    if len < 512 {
        return Err(corrupt(format!(
            "{len} bytes, shorter than the 512-byte header"
        )));
    }
    if bytes[1] != C3D_SIGNATURE {
        return Err(corrupt(format!(
            "no C3D signature (byte 2 is {:#04x}, not {C3D_SIGNATURE:#04x})",
            bytes[1]
        )));
    }
    let parameter_block = bytes[0] as usize;
    if parameter_block < 2 || len < 512 * parameter_block {
        return Err(corrupt(format!(
            "its parameter section at block {parameter_block} is not in the file ({len} bytes)"
        )));
    }
    // c3dio reads the parameters from block 2, where nearly every file has them.
    if parameter_block != 2 {
        return Err(corrupt(format!(
            "its parameter section starts at block {parameter_block}; the reader handles \
             files whose parameters start at block 2 (the usual layout)"
        )));
    }
    let processor = bytes[512 * (parameter_block - 1) + 3];
    let order = match processor {
        0x54 | 0x55 => Order::Little,
        0x56 => Order::Big,
        other => return Err(corrupt(format!("unknown processor type {other:#04x}"))),
    };
    let h = |at: usize| order.u16([bytes[at], bytes[at + 1]]) as usize;
    let data_block = h(16);
    if data_block <= parameter_block || len < 512 * data_block {
        return Err(corrupt(format!(
            "truncated or corrupt: its data section is said to start at block {data_block}, \
             after the parameters at block {parameter_block}, but the file has {len} bytes"
        )));
    }
    let markers = h(2);
    let analog_samples = h(4);
    let (first, last) = (h(6), h(8));
    let per_frame = h(18);
    if markers > MAX_C3D_MARKERS {
        return Err(C3dError::TooMany {
            what: "markers",
            count: markers,
            max: MAX_C3D_MARKERS,
        });
    }
    if analog_samples > MAX_C3D_ANALOG_CHANNELS {
        return Err(C3dError::TooMany {
            what: "analog samples per frame",
            count: analog_samples,
            max: MAX_C3D_ANALOG_CHANNELS,
        });
    }
    if markers == 0 && analog_samples == 0 {
        return Err(corrupt("it holds neither markers nor analog channels"));
    }
    if last < first || last - first + 1 > u16::MAX as usize {
        return Err(corrupt(format!(
            "its header's frames {first} to {last} are not a range"
        )));
    }
    let header_frames = last - first + 1;
    // c3dio sizes its marker table by the header's frames before reading the data.
    if header_frames.saturating_mul(markers).saturating_mul(8) > len {
        return Err(corrupt(format!(
            "truncated: the header declares {header_frames} frames of {markers} markers, \
             more than its {len} bytes hold"
        )));
    }
    if analog_samples > 0 && (per_frame == 0 || analog_samples % per_frame != 0) {
        return Err(corrupt(format!(
            "{analog_samples} analog samples per frame are not a whole number of \
             samples ({per_frame}) per channel"
        )));
    }
    let section = walk(&bytes[512..512 * (data_block - 1)], order)?;
    let dec = processor == 0x55;
    let scale = decode_f32([bytes[12], bytes[13], bytes[14], bytes[15]], order, dec);
    let (per_marker, per_sample) = if scale <= 0.0 { (16, 4) } else { (8, 2) };
    parsed_frames(
        &section,
        order,
        dec,
        markers * per_marker + analog_samples * per_sample,
    )?;
    if let Some(Record {
        kind: 2,
        data: [a, b, ..],
        ..
    }) = section.get("EVENT", "USED")
    {
        let events = order.u16([*a, *b]) as i16;
        if !(0..=18).contains(&events) {
            return Err(corrupt(format!(
                "EVENT:USED is {events}, outside the 0 to 18 time events the reader handles"
            )));
        }
    }
    let used = analog_used(&section, order)?;
    let channels = if analog_samples == 0 {
        0
    } else {
        analog_samples / per_frame
    };
    if used != channels {
        return Err(corrupt(format!(
            "ANALOG:USED is {used} but the header has {channels} analog channels"
        )));
    }
    Ok(Header { markers })
}

/// A parameter record of the section: its group id, upper-case name, type and data.
struct Record<'a> {
    group: i8,
    name: String,
    kind: i8,
    data: &'a [u8],
}

/// The parameter section's groups (name, id) and parameter records.
struct Section<'a> {
    groups: Vec<(String, i8)>,
    records: Vec<Record<'a>>,
}

impl Section<'_> {
    /// The parameter `group:name` (the last group of that name and its last record of that
    /// name win, as in c3dio's maps).
    fn get(&self, group: &str, name: &str) -> Option<&Record<'_>> {
        let id = self.groups.iter().rev().find(|(g, _)| g == group)?.1;
        self.records
            .iter()
            .rev()
            .find(|r| r.group == id && r.name == name)
    }
}

/// Walks the parameter section as `c3dio` does (records from byte 4, each found by the
/// previous one's offset, until a group id 0 or the section's end), checking that every
/// byte a record's parse reads lies inside the section.
fn walk(section: &[u8], order: Order) -> Result<Section<'_>, C3dError> {
    if section.len() < 512 {
        return Err(corrupt("its parameter section is shorter than one block"));
    }
    let past_end = |at: usize| {
        corrupt(format!(
            "its parameter section's record at byte {at} runs past the section's end"
        ))
    };
    let mut out = Section {
        groups: Vec::new(),
        records: Vec::new(),
    };
    let mut at = 4usize;
    while at + 1 < section.len() {
        let id = section[at + 1] as i8;
        if id == 0 {
            break;
        }
        if id == i8::MIN || section[at] as i8 == i8::MIN {
            return Err(corrupt(format!(
                "its parameter section's record at byte {at} has an invalid id or name length"
            )));
        }
        let name_len = (section[at] as i8).unsigned_abs() as usize;
        let name_at = at + 2;
        let name = section
            .get(name_at..name_at + name_len)
            .ok_or_else(|| past_end(at))?;
        let name: String = name.iter().map(|&b| b as char).collect();
        let mut i = name_at + name_len;
        let next = word(section, i, order)? as usize + i;
        i += 2;
        if id < 0 {
            let desc_len = *section.get(i).ok_or_else(|| past_end(at))? as usize;
            section
                .get(i + 1..i + 1 + desc_len)
                .ok_or_else(|| past_end(at))?;
            out.groups.push((name, id.unsigned_abs() as i8));
        } else {
            let kind = *section.get(i).ok_or_else(|| past_end(at))? as i8;
            let size = match kind {
                -1 | 1 => 1,
                2 => 2,
                4 => 4,
                other => {
                    return Err(corrupt(format!(
                        "its parameter section has a record of unknown type {other} at byte {at}"
                    )))
                }
            };
            let dims_len = *section.get(i + 1).ok_or_else(|| past_end(at))? as usize;
            let dims = section
                .get(i + 2..i + 2 + dims_len)
                .ok_or_else(|| past_end(at))?;
            // The element count as c3dio computes it (zero dimensions dropped), which
            // must not overflow.
            let bytes_of_data = dims
                .iter()
                .filter(|&&d| d != 0)
                .try_fold(size, |n: usize, &d| n.checked_mul(d as usize))
                .filter(|&n| n <= section.len())
                .ok_or_else(|| past_end(at))?;
            let data_at = i + 2 + dims_len;
            let data = section
                .get(data_at..data_at + bytes_of_data)
                .ok_or_else(|| past_end(at))?;
            let desc_at = data_at + bytes_of_data;
            let desc_len = *section.get(desc_at).ok_or_else(|| past_end(at))? as usize;
            section
                .get(desc_at + 1..desc_at + 1 + desc_len)
                .ok_or_else(|| past_end(at))?;
            out.records.push(Record {
                group: id,
                name: name.to_ascii_uppercase(),
                kind,
                data,
            });
        }
        if next <= at {
            break;
        }
        at = next;
    }
    Ok(out)
}

/// A record's first element as an integer (c3dio's reading of a count: an int16 as u16,
/// a float truncated, saturating), `None` for other types.
fn first_count(r: &Record<'_>, order: Order, dec: bool) -> Option<usize> {
    match (r.kind, r.data) {
        (2, [a, b, ..]) => Some(order.u16([*a, *b]) as usize),
        (4, [a, b, c, d, ..]) => Some(decode_f32([*a, *b, *c, *d], order, dec) as usize),
        _ => None,
    }
}

/// An f32 as c3dio decodes it (DEC's format: the words swapped, the exponent less one).
fn decode_f32(b: [u8; 4], order: Order, dec: bool) -> f32 {
    if dec {
        let hi = if b[1] == 0 { 0 } else { b[1] - 1 };
        f32::from_le_bytes([b[2], b[3], b[0], hi])
    } else {
        match order {
            Order::Little => f32::from_le_bytes(b),
            Order::Big => f32::from_be_bytes(b),
        }
    }
}

/// TRIAL:ACTUAL_START_FIELD or ACTUAL_END_FIELD as c3dio reads it: two int16 words, low
/// + high × 65535 (the product in 16 bits, so a high word above 1 is refused).
fn field(section: &Section<'_>, name: &str, order: Order) -> Result<Option<usize>, C3dError> {
    let Some(r) = section.get("TRIAL", name) else {
        return Ok(None);
    };
    match (r.kind, r.data) {
        (2, [a, b, c, d]) => {
            let low = order.u16([*a, *b]) as usize;
            let high = order.u16([*c, *d]);
            match high.checked_mul(65535) {
                Some(h) => Ok(Some(low + h as usize)),
                None => Err(corrupt(format!(
                    "TRIAL:{name} is beyond the {} frames the reader handles",
                    65535 * 2
                ))),
            }
        }
        _ => Ok(None),
    }
}

/// The frame count c3dio will derive from the parameters (POINT:FRAMES, the trial's
/// fields, POINT:LONG_FRAMES) before it caps it by the data's length, computed without
/// overflow; refuses a count whose data size would overflow.
fn parsed_frames(
    section: &Section<'_>,
    order: Order,
    dec: bool,
    bytes_per_frame: usize,
) -> Result<usize, C3dError> {
    let mut frames = section
        .get("POINT", "FRAMES")
        .and_then(|r| first_count(r, order, dec))
        .unwrap_or(0);
    if let (Some(start), Some(end)) = (
        field(section, "ACTUAL_START_FIELD", order)?,
        field(section, "ACTUAL_END_FIELD", order)?,
    ) {
        let Some(n) = end.checked_sub(start) else {
            return Err(corrupt(format!(
                "TRIAL:ACTUAL_END_FIELD {end} is before ACTUAL_START_FIELD {start}"
            )));
        };
        frames = n + 1;
    }
    if let Some(r) = section.get("POINT", "LONG_FRAMES") {
        let long = first_count(r, order, dec).unwrap_or(0);
        frames = frames.max(long);
    }
    if frames.checked_mul(bytes_per_frame).is_none() {
        return Err(corrupt(format!(
            "its parameters declare {frames} frames, beyond any file"
        )));
    }
    Ok(frames)
}

/// ANALOG:USED (0 if absent), refused if it is not a count.
fn analog_used(section: &Section<'_>, order: Order) -> Result<usize, C3dError> {
    let Some(r) = section.get("ANALOG", "USED") else {
        return Ok(0);
    };
    match (r.kind, r.data) {
        (1, [b, ..]) => Ok(*b as usize),
        (2, [a, b, ..]) => usize::try_from(order.u16([*a, *b]) as i16)
            .map_err(|_| corrupt("ANALOG:USED is negative")),
        _ => Err(corrupt("ANALOG:USED is not a count")),
    }
}

/// Parses the bytes with `c3dio` after [`check_header`]; a panic inside the parser (a
/// corruption the checks did not foresee) is caught and refused like any other.
fn parse(bytes: &[u8]) -> Result<(C3d, Header), C3dError> {
    let header = check_header(bytes)?;
    let parsed = std::panic::catch_unwind(|| C3d::from_bytes(bytes).map_err(|e| format!("{e:?}")));
    match parsed {
        Ok(Ok(c3d)) => Ok((c3d, header)),
        Ok(Err(e)) => Err(corrupt(e)),
        Err(_) => Err(corrupt("the C3D parser failed on its contents")),
    }
}

/// The index of `label` among `labels` (trimmed; an exact match, else the one match
/// ignoring case), or `None`.
fn find(labels: &[String], label: &str) -> Option<usize> {
    let label = label.trim();
    if let Some(i) = labels.iter().position(|l| l.trim() == label) {
        return Some(i);
    }
    let mut matches = labels
        .iter()
        .enumerate()
        .filter(|(_, l)| l.trim().eq_ignore_ascii_case(label));
    match (matches.next(), matches.next()) {
        (Some((i, _)), None) => Some(i),
        _ => None,
    }
}

/// The labels as a refusal lists them.
fn listed(labels: &[String]) -> String {
    if labels.is_empty() {
        return "none".to_string();
    }
    let mut out = labels
        .iter()
        .take(LABELS_LISTED)
        .map(|l| l.trim().to_string())
        .collect::<Vec<_>>()
        .join(", ");
    if labels.len() > LABELS_LISTED {
        out.push_str(&format!(", and {} more", labels.len() - LABELS_LISTED));
    }
    out
}

/// The analog channels' labels, one per channel (a missing label is `ANALOG<i>`).
fn channel_labels(c3d: &C3d) -> Vec<String> {
    (0..c3d.analog.cols())
        .map(|i| {
            c3d.analog
                .labels
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("ANALOG{}", i + 1))
        })
        .collect()
}

/// The markers' labels, one per marker.
fn marker_labels(c3d: &C3d) -> Vec<String> {
    (0..c3d.points.cols())
        .map(|i| {
            c3d.points
                .labels
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("POINT{}", i + 1))
        })
        .collect()
}

fn channel(labels: &[String], label: &str) -> Result<usize, C3dError> {
    find(labels, label).ok_or_else(|| C3dError::UnknownChannel {
        label: label.to_string(),
        available: listed(labels),
    })
}

fn marker(labels: &[String], label: &str) -> Result<usize, C3dError> {
    find(labels, label).ok_or_else(|| C3dError::UnknownMarker {
        label: label.to_string(),
        available: listed(labels),
    })
}

/// A channel's ANALOG:UNITS entry, trimmed.
pub(super) fn unit_of(c3d: &C3d, i: usize) -> String {
    c3d.analog
        .units
        .get(i)
        .map(|u| u.trim().to_string())
        .unwrap_or_default()
}

/// Refuses an angle channel whose unit names an angle other than `units`.
fn check_angle_unit(c3d: &C3d, labels: &[String], i: usize, units: Units) -> Result<(), C3dError> {
    let unit = unit_of(c3d, i);
    let named = match unit.to_ascii_lowercase().as_str() {
        "deg" | "degree" | "degrees" | "°" => Some(Units::Deg),
        "rad" | "radian" | "radians" => Some(Units::Rad),
        _ => None,
    };
    match named {
        Some(u) if u != units => Err(C3dError::UnitMismatch {
            label: labels[i].clone(),
            unit,
            given: match units {
                Units::Rad => "rad",
                Units::Deg => "deg",
            },
        }),
        _ => Ok(()),
    }
}

/// Metres per unit of POINT:UNITS, if it is a length unit.
pub(super) fn point_metres(c3d: &C3d) -> Option<f64> {
    metres_per(&c3d.points.units.iter().collect::<String>())
}

/// Metres per unit of a length unit (m, cm, mm), if it is one.
fn metres_per(unit: &str) -> Option<f64> {
    match unit.trim().to_ascii_lowercase().as_str() {
        "m" => Some(1.0),
        "cm" => Some(0.01),
        "mm" => Some(0.001),
        _ => None,
    }
}

/// The analog values of channel `i` at rows `start, start + step, ...` (`count` of them).
fn analog_column(c3d: &C3d, i: usize, step: usize, count: usize) -> Vec<f64> {
    (0..count).map(|k| c3d.analog.analog[k * step][i]).collect()
}

/// Refuses an infinite value; refuses or fills NaN (`gaps`) by linear interpolation in
/// `time`. Returns how many were filled.
fn fill(
    time: &[f64],
    values: &mut [f64],
    gaps: GapPolicy,
    what: &str,
    refuse: impl Fn(usize) -> C3dError,
    infinite: impl Fn(usize, f64) -> C3dError,
) -> Result<usize, C3dError> {
    if let Some(k) = values.iter().position(|v| v.is_infinite()) {
        return Err(infinite(k, values[k]));
    }
    let n = values.len();
    let mut filled = 0;
    let mut i = 0;
    while i < n {
        if !values[i].is_nan() {
            i += 1;
            continue;
        }
        if gaps == GapPolicy::Refuse {
            return Err(refuse(i));
        }
        let start = i;
        while i < n && values[i].is_nan() {
            i += 1;
        }
        if start == 0 || i == n {
            let (edge, at) = if start == 0 {
                ("start", 0)
            } else {
                ("end", start)
            };
            return Err(C3dError::GapAtEdge {
                what: what.to_string(),
                edge,
                time: time[at],
            });
        }
        let (t0, v0, t1, v1) = (time[start - 1], values[start - 1], time[i], values[i]);
        for k in start..i {
            values[k] = v0 + (v1 - v0) * (time[k] - t0) / (t1 - t0);
            filled += 1;
        }
    }
    Ok(filled)
}

/// Reads the tilt and sway `request` names from a C3D file's `bytes` into a
/// [`Recording`] (units as [`C3dRequest::units`]; the caller converts), by the rules of
/// [`crate::c3d`]: the time from the file's rates, the tilt from an analog channel, the
/// sway from an analog channel, markers or the centre of pressure. The recording's
/// `layout` describes what was read (`c3d`) and carries the warnings.
pub fn read_c3d(bytes: &[u8], request: &C3dRequest) -> Result<Recording, C3dError> {
    let (c3d, header) = parse(bytes)?;
    let analog = channel_labels(&c3d);
    let markers = marker_labels(&c3d);
    let header_frames =
        (c3d.points.last_frame as usize + 1).saturating_sub(c3d.points.first_frame as usize);
    let frames_read = if header.markers > 0 {
        c3d.points.rows()
    } else {
        c3d.analog.rows() / (c3d.analog.samples_per_channel_per_frame as usize).max(1)
    };
    // The header's frame count saturates at 65535 (longer files give POINT:LONG_FRAMES).
    if frames_read < header_frames && header_frames < u16::MAX as usize {
        return Err(corrupt(format!(
            "truncated: its header declares {header_frames} frames but the file holds {frames_read}"
        )));
    }
    let tilt = channel(&analog, &request.tilt)?;
    check_angle_unit(&c3d, &analog, tilt, request.units)?;
    let point_rate = c3d.points.frame_rate as f64;
    let analog_rate = c3d.analog.rate as f64;
    let per_frame = (c3d.analog.samples_per_channel_per_frame as usize).max(1);
    if !(analog_rate.is_finite() && analog_rate > 0.0) {
        return Err(C3dError::Rate(format!(
            "ANALOG:RATE {analog_rate} Hz is not a positive rate"
        )));
    }
    let markers_used = matches!(request.sway, SwaySource::Markers { .. });
    if markers_used || header.markers > 0 {
        if !(point_rate.is_finite() && point_rate > 0.0) {
            return Err(C3dError::Rate(format!(
                "POINT:RATE {point_rate} Hz is not a positive rate"
            )));
        }
        let expected = point_rate * per_frame as f64;
        if (analog_rate - expected).abs() > 1e-6 * expected {
            return Err(C3dError::Rate(format!(
                "ANALOG:RATE {analog_rate} Hz is not the {per_frame} analog samples per frame \
                 times POINT:RATE {point_rate} Hz"
            )));
        }
    }
    let first_frame = (c3d.points.first_frame as usize).max(1);
    let t0 = (first_frame - 1) as f64 * per_frame as f64 / analog_rate;
    let analog_rows = c3d.analog.rows();
    let mut layout = Layout {
        time_from: TimeSource::Rate,
        ..Layout::default()
    };
    let units = request.units;
    let unit_name = match units {
        Units::Rad => "rad",
        Units::Deg => "deg",
    };
    let point_units: String = c3d
        .points
        .units
        .iter()
        .collect::<String>()
        .trim()
        .to_string();
    let mut source = C3dSource {
        point_rate,
        analog_rate,
        rate: analog_rate,
        tilt: format!("analog channel {}", analog[tilt].trim()),
        sway: String::new(),
        point_units: point_units.clone(),
        marker_distance_m: None,
    };
    let (time, tilt_values, mut sway) = match &request.sway {
        SwaySource::Channel { label } => {
            let i = channel(&analog, label)?;
            check_angle_unit(&c3d, &analog, i, units)?;
            source.sway = format!("analog channel {}", analog[i].trim());
            let time: Vec<f64> = (0..analog_rows)
                .map(|k| t0 + k as f64 / analog_rate)
                .collect();
            (
                time,
                analog_column(&c3d, tilt, 1, analog_rows),
                analog_column(&c3d, i, 1, analog_rows),
            )
        }
        SwaySource::Cop {
            label,
            negative,
            com_height,
        } => {
            super::check_com_height(*com_height)?;
            let i = channel(&analog, label)?;
            let unit = unit_of(&c3d, i);
            let Some(scale) = metres_per(&unit) else {
                return Err(C3dError::CopUnit {
                    label: analog[i].clone(),
                    unit,
                });
            };
            let sign = if *negative { -1.0 } else { 1.0 };
            source.sway = format!(
                "centre of pressure {}{} ({unit}) / {com_height} m, in {unit_name}",
                if *negative { "-" } else { "" },
                analog[i].trim()
            );
            let time: Vec<f64> = (0..analog_rows)
                .map(|k| t0 + k as f64 / analog_rate)
                .collect();
            let sway: Vec<f64> = analog_column(&c3d, i, 1, analog_rows)
                .into_iter()
                .map(|v| in_units(sign * v * scale / com_height, units))
                .collect();
            (time, analog_column(&c3d, tilt, 1, analog_rows), sway)
        }
        SwaySource::Plate { plate, com_height } => {
            super::check_com_height(*com_height)?;
            let cop = super::force_plate::plate_cop(&c3d, *plate, &analog)?;
            source.sway = format!(
                "centre of pressure of {} along the lab's {} axis / {com_height} m, in {unit_name}",
                cop.description, request.axes.anterior
            );
            let time: Vec<f64> = (0..analog_rows)
                .map(|k| t0 + k as f64 / analog_rate)
                .collect();
            let sway: Vec<f64> = cop
                .points
                .iter()
                .map(|p| in_units(request.axes.anterior.of(*p) / com_height, units))
                .collect();
            (time, analog_column(&c3d, tilt, 1, analog_rows), sway)
        }
        SwaySource::Markers {
            ankle,
            hip,
            shoulder,
        } => {
            let a = marker(&markers, ankle)?;
            let h = match hip {
                Some(label) => Some(marker(&markers, label)?),
                None => None,
            };
            let s = marker(&markers, shoulder)?;
            let frames = c3d.points.rows().min(analog_rows / per_frame);
            let time: Vec<f64> = (0..frames)
                .map(|k| (first_frame - 1 + k) as f64 / point_rate)
                .collect();
            let length_scale = metres_per(&point_units);
            let mut sway = Vec::with_capacity(frames);
            let mut distance = 0.0;
            let mut valid = 0usize;
            #[allow(clippy::needless_range_loop)] // k indexes the marker table too
            for k in 0..frames {
                let at = |j: usize| -> Option<[f64; 3]> {
                    let p = c3d.points.points[k][j];
                    let xyz = [p.point[0] as f64, p.point[1] as f64, p.point[2] as f64];
                    (p.residual >= 0.0 && xyz.iter().all(|v| v.is_finite())).then_some(xyz)
                };
                let involved: Vec<usize> = [Some(a), h, Some(s)].into_iter().flatten().collect();
                if let Some(&bad) = involved.iter().find(|&&j| at(j).is_none()) {
                    let edge = if k == 0 {
                        Some("start")
                    } else if k + 1 == frames {
                        Some("end")
                    } else {
                        None
                    };
                    if let (GapPolicy::Interpolate, Some(edge)) = (request.gaps, edge) {
                        return Err(C3dError::GapAtEdge {
                            what: format!("marker '{}'", markers[bad].trim()),
                            edge,
                            time: time[k],
                        });
                    }
                    if request.gaps == GapPolicy::Refuse {
                        return Err(C3dError::InvalidMarker {
                            label: markers[bad].trim().to_string(),
                            frame: first_frame + k,
                            time: time[k],
                        });
                    }
                    sway.push(f64::NAN);
                    continue;
                }
                let (pa, ps) = (at(a).unwrap_or_default(), at(s).unwrap_or_default());
                let (angle, upper, upper_name) = match h {
                    None => (sway_angle(&request.axes, pa, ps), ps, markers[s].trim()),
                    Some(h) => {
                        let ph = at(h).unwrap_or_default();
                        (
                            com_angle(&request.axes, pa, ph, ps),
                            com_point(pa, ph, ps),
                            "the centre of mass",
                        )
                    }
                };
                let Some(angle) = angle else {
                    return Err(C3dError::Degenerate {
                        from: markers[a].trim().to_string(),
                        to: upper_name.to_string(),
                        frame: first_frame + k,
                    });
                };
                distance += (0..3)
                    .map(|c| (upper[c] - pa[c]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                valid += 1;
                sway.push(in_units(angle, units));
            }
            if let (Some(scale), true) = (length_scale, valid > 0) {
                source.marker_distance_m = Some(distance / valid as f64 * scale);
            }
            source.rate = point_rate;
            source.sway = format!(
                "markers {} -> {}{} (anterior {}, vertical {}), in {unit_name}",
                markers[a].trim(),
                match h {
                    Some(h) => format!("{} -> ", markers[h].trim()),
                    None => String::new(),
                },
                markers[s].trim(),
                request.axes.anterior,
                request.axes.vertical,
            );
            if h.is_some() {
                source
                    .sway
                    .push_str(" (centre of mass: Winter's legs and HAT fractions)");
            }
            if per_frame > 1 {
                layout.warnings.push(format!(
                    "the tilt channel {} ({analog_rate} Hz) is taken at the {point_rate} Hz marker frames (every {per_frame}th sample, unfiltered)",
                    analog[tilt].trim()
                ));
            }
            (time, analog_column(&c3d, tilt, per_frame, frames), sway)
        }
    };
    if time.len() < 2 {
        return Err(C3dError::TooFewSamples(time.len()));
    }
    let mut tilt_values = tilt_values;
    let tilt_label = analog[tilt].trim().to_string();
    let analog_refusal = |label: String| {
        let time = time.clone();
        move |k: usize| C3dError::AnalogGap {
            label: label.clone(),
            sample: k,
            time: time[k],
        }
    };
    let infinite = |label: String| {
        move |k: usize, value: f64| C3dError::BadAnalog {
            label: label.clone(),
            sample: k,
            value,
        }
    };
    let mut gaps_filled = fill(
        &time,
        &mut tilt_values,
        request.gaps,
        &format!("analog channel '{tilt_label}'"),
        analog_refusal(tilt_label.clone()),
        infinite(tilt_label.clone()),
    )?;
    let sway_name = match &request.sway {
        SwaySource::Channel { label } | SwaySource::Cop { label, .. } => label.clone(),
        SwaySource::Plate { plate, .. } => format!("the centre of pressure of force plate {plate}"),
        SwaySource::Markers { .. } => "the marker sway".to_string(),
    };
    gaps_filled += fill(
        &time,
        &mut sway,
        request.gaps,
        &sway_name,
        analog_refusal(sway_name.clone()),
        infinite(sway_name.clone()),
    )?;
    let lines: Vec<u64> = (1..=time.len() as u64).collect();
    layout.c3d = Some(source);
    Ok(Recording {
        time,
        tilt: tilt_values,
        sway,
        lines,
        gaps_filled,
        layout,
    })
}

/// An angle in rad as a value in `units`.
fn in_units(rad: f64, units: Units) -> f64 {
    match units {
        Units::Rad => rad,
        Units::Deg => rad.to_degrees(),
    }
}
