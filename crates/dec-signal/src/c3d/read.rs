//! A C3D file's bytes checked before `c3dio` parses them: the header and the parameter
//! section (signature, block pointers, counts against the file's length), so that no
//! corrupt file panics or allocates past a few times its size; then the parse
//! (`recording.rs` picks the channels and markers from it).

use c3dio::C3d;

use super::C3dError;

/// The second byte of every C3D file (its first is the parameter section's block).
pub const C3D_SIGNATURE: u8 = 0x50;

/// The most markers a file may declare.
pub const MAX_C3D_MARKERS: usize = 10_000;

/// The most analog samples per marker frame (channels × samples per channel) a file may
/// declare.
pub const MAX_C3D_ANALOG_CHANNELS: usize = 10_000;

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
pub(super) struct Header {
    /// POINT markers the header declares.
    pub(super) markers: usize,
}

pub(super) fn corrupt(why: impl Into<String>) -> C3dError {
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
pub(super) fn parse(bytes: &[u8]) -> Result<(C3d, Header), C3dError> {
    let header = check_header(bytes)?;
    let parsed = std::panic::catch_unwind(|| C3d::from_bytes(bytes).map_err(|e| format!("{e:?}")));
    match parsed {
        Ok(Ok(c3d)) => Ok((c3d, header)),
        Ok(Err(e)) => Err(corrupt(e)),
        Err(_) => Err(corrupt("the C3D parser failed on its contents")),
    }
}
