//! The C3D parameter section: groups of typed, dimensioned parameters.
//!
//! The section starts with four bytes (reserved, key 0x50, number of 512-byte blocks,
//! processor type) and then holds a chain of records. Each record starts with the length of
//! its name (negative = locked, 0 = end of the section), an id (negative: a group with that
//! id; positive: a parameter of group `id`), the name, and a 16-bit offset from that offset
//! word to the next record (0 = last). A group record then has its description; a parameter
//! record has its type (-1 char, 1 byte, 2 int16, 4 float), its number of dimensions, the
//! dimensions (one byte each), the data in column-major order, and its description.
//!
//! A parameter with no dimensions holds a single value; a parameter with a zero dimension holds
//! none (Vicon writes optional parameters that way). Character parameters store strings along
//! their first dimension: `[32, 40]` is forty 32-character labels.

use super::header::{trim_c3d_string, Processor};

/// The data of a parameter, in the file's (column-major) order.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamData {
    /// Characters (type -1).
    Char(Vec<u8>),
    /// Bytes (type 1); read as signed by [`Parameters::get_ints`], as the reference readers do.
    Byte(Vec<u8>),
    /// 16-bit integers (type 2).
    Int(Vec<i16>),
    /// 32-bit floats (type 4).
    Float(Vec<f32>),
}

impl ParamData {
    /// The type code written in the file: -1, 1, 2 or 4.
    pub fn type_code(&self) -> i8 {
        match self {
            ParamData::Char(_) => -1,
            ParamData::Byte(_) => 1,
            ParamData::Int(_) => 2,
            ParamData::Float(_) => 4,
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            ParamData::Char(v) | ParamData::Byte(v) => v.len(),
            ParamData::Int(v) => v.len(),
            ParamData::Float(v) => v.len(),
        }
    }

    /// Whether there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Name (upper case by convention, e.g. `USED`).
    pub name: String,
    /// Free text.
    pub description: String,
    /// Whether the file marks it locked (negative name length).
    pub locked: bool,
    /// Dimensions, first varying fastest; empty for a scalar.
    pub dimensions: Vec<usize>,
    /// The values.
    pub data: ParamData,
}

impl Parameter {
    /// A parameter of `data` with these dimensions (`data.len()` must be their product, or 1
    /// for no dimensions).
    pub fn new(name: &str, dimensions: Vec<usize>, data: ParamData) -> Parameter {
        Parameter {
            name: name.to_string(),
            description: String::new(),
            locked: false,
            dimensions,
            data,
        }
    }

    /// A scalar 16-bit integer.
    pub fn int(name: &str, v: i16) -> Parameter {
        Parameter::new(name, vec![], ParamData::Int(vec![v]))
    }

    /// A vector of 16-bit integers.
    pub fn ints(name: &str, v: Vec<i16>) -> Parameter {
        Parameter::new(name, vec![v.len()], ParamData::Int(v))
    }

    /// A scalar float.
    pub fn float(name: &str, v: f32) -> Parameter {
        Parameter::new(name, vec![], ParamData::Float(vec![v]))
    }

    /// A float array with these dimensions.
    pub fn floats(name: &str, dimensions: Vec<usize>, v: Vec<f32>) -> Parameter {
        Parameter::new(name, dimensions, ParamData::Float(v))
    }

    /// One string (dimensions `[len]`).
    pub fn string(name: &str, s: &str) -> Parameter {
        Parameter::new(name, vec![s.len()], ParamData::Char(s.as_bytes().to_vec()))
    }

    /// Strings padded with spaces to a common length (dimensions `[len, count]`; length at
    /// least 1).
    pub fn strings<S: AsRef<str>>(name: &str, v: &[S]) -> Parameter {
        let len = v.iter().map(|s| s.as_ref().len()).max().unwrap_or(0).max(1);
        let mut data = Vec::with_capacity(len * v.len());
        for s in v {
            let b = s.as_ref().as_bytes();
            data.extend_from_slice(b);
            data.resize(data.len() + len - b.len(), b' ');
        }
        Parameter::new(name, vec![len, v.len()], ParamData::Char(data))
    }

    /// The values as integers (bytes signed), or `None` for character or float data.
    pub fn ints_value(&self) -> Option<Vec<i32>> {
        match &self.data {
            ParamData::Byte(v) => Some(v.iter().map(|&b| b as i8 as i32).collect()),
            ParamData::Int(v) => Some(v.iter().map(|&x| x as i32).collect()),
            _ => None,
        }
    }

    /// The values as floats (integers converted), or `None` for character data.
    pub fn floats_value(&self) -> Option<Vec<f64>> {
        match &self.data {
            ParamData::Byte(v) => Some(v.iter().map(|&b| b as i8 as f64).collect()),
            ParamData::Int(v) => Some(v.iter().map(|&x| x as f64).collect()),
            ParamData::Float(v) => Some(v.iter().map(|&x| x as f64).collect()),
            ParamData::Char(_) => None,
        }
    }

    /// The values as strings, trimmed of trailing spaces and NULs: one per column of the
    /// first dimension (a scalar or one-dimensional parameter is one string), or `None` for
    /// numeric data.
    pub fn strings_value(&self) -> Option<Vec<String>> {
        let ParamData::Char(v) = &self.data else {
            return None;
        };
        let len = match self.dimensions.first() {
            None => 1,
            Some(&n) => n,
        };
        if len == 0 || v.is_empty() {
            return Some(Vec::new());
        }
        Some(v.chunks(len).map(trim_c3d_string).collect())
    }

    /// The first value as a count: integers read as unsigned 16-bit (files store counts above
    /// 32767 that way), floats rounded; `None` when empty, negative or not numeric.
    pub fn count_value(&self) -> Option<usize> {
        match &self.data {
            ParamData::Int(v) => v.first().map(|&x| x as u16 as usize),
            ParamData::Byte(v) => v.first().map(|&x| x as usize),
            ParamData::Float(v) => v
                .first()
                .filter(|x| x.is_finite() && **x >= 0.0 && **x < 1e12)
                .map(|&x| x.round() as usize),
            ParamData::Char(_) => None,
        }
    }

    fn encoded_len(&self) -> usize {
        let size = match self.data {
            ParamData::Char(_) | ParamData::Byte(_) => 1,
            ParamData::Int(_) => 2,
            ParamData::Float(_) => 4,
        };
        // name length, id, name, offset, type, number of dims, dims, data, description.
        2 + self.name.len()
            + 2
            + 2
            + self.dimensions.len()
            + size * self.data.len()
            + 1
            + self.description.len()
    }
}

/// One group of parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Group id (1 to 127) as the file numbers it.
    pub id: u8,
    /// Name (e.g. `POINT`); empty for parameters whose group record is missing.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Whether the file marks it locked.
    pub locked: bool,
    /// The parameters, in file order.
    pub parameters: Vec<Parameter>,
}

impl Group {
    /// An empty group.
    pub fn new(id: u8, name: &str) -> Group {
        Group {
            id,
            name: name.to_string(),
            description: String::new(),
            locked: false,
            parameters: Vec::new(),
        }
    }

    /// The parameter named `name` (ASCII case-insensitive).
    pub fn get(&self, name: &str) -> Option<&Parameter> {
        self.parameters
            .iter()
            .find(|p| p.name.eq_ignore_ascii_case(name))
    }

    /// Sets (replacing one of the same name, keeping its position and description) a
    /// parameter.
    pub fn set(&mut self, mut p: Parameter) {
        match self
            .parameters
            .iter_mut()
            .find(|q| q.name.eq_ignore_ascii_case(&p.name))
        {
            Some(q) => {
                if p.description.is_empty() {
                    p.description = std::mem::take(&mut q.description);
                }
                p.locked = q.locked;
                *q = p;
            }
            None => self.parameters.push(p),
        }
    }

    /// Removes the parameter named `name`, if any.
    pub fn remove(&mut self, name: &str) {
        self.parameters
            .retain(|p| !p.name.eq_ignore_ascii_case(name));
    }
}

/// The parameter section of a C3D file: see the module documentation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Parameters {
    /// The groups, in file order.
    pub groups: Vec<Group>,
}

/// A problem in the parameter section: the byte offset (from the start of the file) and what
/// is wrong there.
#[derive(Debug, Clone, PartialEq)]
pub struct ParseError {
    /// Byte offset in the file.
    pub offset: usize,
    /// What is wrong.
    pub message: String,
}

impl Parameters {
    /// The group named `name` (ASCII case-insensitive).
    pub fn group(&self, name: &str) -> Option<&Group> {
        self.groups
            .iter()
            .find(|g| !g.name.is_empty() && g.name.eq_ignore_ascii_case(name))
    }

    /// The group named `name`, created (with the next free id) if absent.
    pub fn group_mut(&mut self, name: &str) -> &mut Group {
        if let Some(i) = self
            .groups
            .iter()
            .position(|g| !g.name.is_empty() && g.name.eq_ignore_ascii_case(name))
        {
            return &mut self.groups[i];
        }
        let id = (1..=127u8)
            .find(|id| self.groups.iter().all(|g| g.id != *id))
            .unwrap_or(127);
        self.groups.push(Group::new(id, name));
        let last = self.groups.len() - 1;
        &mut self.groups[last]
    }

    /// Removes the group named `name`, if any.
    pub fn remove_group(&mut self, name: &str) {
        self.groups
            .retain(|g| g.name.is_empty() || !g.name.eq_ignore_ascii_case(name));
    }

    /// The parameter `group:name`.
    pub fn get(&self, group: &str, name: &str) -> Option<&Parameter> {
        self.group(group)?.get(name)
    }

    /// `group:name` as integers (byte and int16 parameters), `None` if absent or not integer.
    pub fn get_ints(&self, group: &str, name: &str) -> Option<Vec<i32>> {
        self.get(group, name)?.ints_value()
    }

    /// `group:name` as floats (any numeric parameter), `None` if absent or character data.
    pub fn get_floats(&self, group: &str, name: &str) -> Option<Vec<f64>> {
        self.get(group, name)?.floats_value()
    }

    /// `group:name` as trimmed strings, `None` if absent or numeric.
    pub fn get_strings(&self, group: &str, name: &str) -> Option<Vec<String>> {
        self.get(group, name)?.strings_value()
    }

    /// The first value of `group:name` as a count (see [`Parameter::count_value`]).
    pub fn get_count(&self, group: &str, name: &str) -> Option<usize> {
        self.get(group, name)?.count_value()
    }

    /// The first value of `group:name` as a float.
    pub fn get_float(&self, group: &str, name: &str) -> Option<f64> {
        self.get_floats(group, name)?.first().copied()
    }

    /// `group:BASE`, then `group:BASE2`, `group:BASE3`... concatenated (strings), stopping at
    /// the first one absent.
    pub fn get_strings_continued(&self, group: &str, base: &str) -> Option<Vec<String>> {
        let mut all = self.get_strings(group, base)?;
        for i in 2.. {
            match self.get_strings(group, &format!("{base}{i}")) {
                Some(more) => all.extend(more),
                None => break,
            }
        }
        Some(all)
    }

    /// Like [`Parameters::get_strings_continued`], for numeric parameters (`SCALE`, `SCALE2`...).
    pub fn get_floats_continued(&self, group: &str, base: &str) -> Option<Vec<f64>> {
        let mut all = self.get_floats(group, base)?;
        for i in 2.. {
            match self.get_floats(group, &format!("{base}{i}")) {
                Some(more) => all.extend(more),
                None => break,
            }
        }
        Some(all)
    }

    /// Parses the records of a parameter section. `bytes` is the whole file; the records start
    /// at `start` (just after the section's four-byte preamble). Every read is bounded by the
    /// file's length; a record whose contents run past the end of the file, or a chain of
    /// records that does not move forward, is an error.
    ///
    /// `section_end` is where the section must end at the latest (the start of the data
    /// section): a record pointing there or beyond is the last one (SGI writers leave such a
    /// pointer in their last record).
    pub fn parse(
        bytes: &[u8],
        start: usize,
        section_end: usize,
        p: Processor,
    ) -> Result<Parameters, ParseError> {
        let section_end = section_end.min(bytes.len());
        let err = |offset: usize, message: String| ParseError { offset, message };
        let mut groups: Vec<Group> = Vec::new();
        let mut orphans: Vec<(u8, Parameter)> = Vec::new();
        let mut pos = start;
        loop {
            let head = bytes.get(pos..pos + 2).ok_or_else(|| {
                err(
                    pos,
                    "the parameter section runs past the end of the file".into(),
                )
            })?;
            let name_len_raw = head[0] as i8;
            let id = head[1] as i8;
            if name_len_raw == 0 || id == 0 {
                // Name length 0 ends the section; so does id 0 (no group has it), which is
                // what the zero padding of the last block reads as.
                break;
            }
            let name_len = name_len_raw.unsigned_abs() as usize;
            let locked = name_len_raw < 0;
            let name_at = pos + 2;
            let name_bytes = bytes.get(name_at..name_at + name_len).ok_or_else(|| {
                err(
                    name_at,
                    "a parameter name runs past the end of the file".into(),
                )
            })?;
            if !name_bytes
                .iter()
                .all(|c| c.is_ascii_graphic() || *c == b' ')
            {
                return Err(err(
                    name_at,
                    format!(
                        "a parameter name is not text ({:?})",
                        String::from_utf8_lossy(name_bytes)
                    ),
                ));
            }
            let name = trim_c3d_string(name_bytes);
            let off_at = name_at + name_len;
            let off = bytes
                .get(off_at..off_at + 2)
                .map(|b| p.u16([b[0], b[1]]) as usize)
                .ok_or_else(|| err(off_at, "the parameter section is cut short".into()))?;
            let next = if off == 0 || off_at + off >= section_end {
                None
            } else {
                Some(off_at + off)
            };
            let limit = next.unwrap_or(bytes.len()).min(bytes.len());
            let last_name = name.clone();
            let mut cur = Cursor {
                bytes,
                pos: off_at + 2,
                name: &name,
            };
            let cur_end;
            if id < 0 {
                let desc_len = cur.take(1, "the description length")?[0] as usize;
                let description = trim_c3d_string(cur.take(desc_len, "the description")?);
                cur_end = cur.pos;
                let gid = id.unsigned_abs();
                match groups.iter_mut().find(|g| g.id == gid) {
                    Some(g) if g.name.is_empty() => {
                        g.name = name;
                        g.description = description;
                        g.locked = locked;
                    }
                    Some(_) => {
                        return Err(err(pos, format!("group id {gid} is used twice")));
                    }
                    None => groups.push(Group {
                        id: gid,
                        name,
                        description,
                        locked,
                        parameters: Vec::new(),
                    }),
                }
            } else {
                let kind = cur.take(1, "the type")?[0] as i8;
                let size = match kind {
                    -1 | 1 => 1,
                    2 => 2,
                    4 => 4,
                    other => {
                        return Err(err(
                            cur.pos - 1,
                            format!("parameter {name:?} has an unknown type {other}"),
                        ))
                    }
                };
                let nd = cur.take(1, "the number of dimensions")?[0] as usize;
                let dims: Vec<usize> = cur
                    .take(nd, "the dimensions")?
                    .iter()
                    .map(|&d| d as usize)
                    .collect();
                // At most 255 dimensions of at most 255: the product is checked, and the data
                // must lie in the file before anything is allocated.
                let count = dims
                    .iter()
                    .try_fold(1usize, |a, &d| a.checked_mul(d))
                    .ok_or_else(|| {
                        err(cur.pos, format!("parameter {name:?} is impossibly large"))
                    })?;
                let nbytes = count.checked_mul(size).ok_or_else(|| {
                    err(cur.pos, format!("parameter {name:?} is impossibly large"))
                })?;
                let raw = cur.take(nbytes, "the data")?;
                let data = match kind {
                    -1 => ParamData::Char(raw.to_vec()),
                    1 => ParamData::Byte(raw.to_vec()),
                    2 => ParamData::Int(raw.chunks_exact(2).map(|c| p.i16([c[0], c[1]])).collect()),
                    _ => ParamData::Float(
                        raw.chunks_exact(4)
                            .map(|c| p.f32([c[0], c[1], c[2], c[3]]))
                            .collect(),
                    ),
                };
                if cur.pos >= limit {
                    return Err(err(
                        cur.pos,
                        format!(
                            "parameter {:?} has no room for its description before the next \
                             record (its data overlap it or the pointer is wrong)",
                            cur.name
                        ),
                    ));
                }
                let desc_len = cur.take(1, "the description length")?[0] as usize;
                let description = trim_c3d_string(cur.take(desc_len, "the description")?);
                cur_end = cur.pos;
                orphans.push((
                    id as u8,
                    Parameter {
                        name,
                        description,
                        locked,
                        dimensions: dims,
                        data,
                    },
                ));
            }
            if cur_end > section_end {
                return Err(err(
                    pos,
                    format!(
                        "record {last_name:?} runs to byte {cur_end}, into the data section \
                         (which starts at byte {section_end})"
                    ),
                ));
            }
            if let Some(n) = next {
                if cur_end > n {
                    return Err(err(
                        off_at,
                        format!(
                            "record {:?} ends at byte {cur_end} but points to the next record at \
                             byte {n}, inside it",
                            last_name
                        ),
                    ));
                }
            }
            match next {
                None => break,
                Some(n) if n <= pos => {
                    return Err(err(off_at, "the parameter chain points backwards".into()))
                }
                Some(n) if n > bytes.len() => {
                    return Err(err(
                        off_at,
                        format!(
                            "a parameter record points to byte {n}, past the end of the file \
                             ({} bytes)",
                            bytes.len()
                        ),
                    ))
                }
                Some(n) => pos = n,
            }
        }
        for (gid, param) in orphans {
            match groups.iter_mut().find(|g| g.id == gid) {
                Some(g) => g.parameters.push(param),
                None => {
                    let mut g = Group::new(gid, "");
                    g.parameters.push(param);
                    groups.push(g);
                }
            }
        }
        Ok(Parameters { groups })
    }

    /// Encodes the section (preamble included) in Intel byte order, padded to whole blocks.
    /// Groups without a name are left out. Fails when a name is longer than 127 bytes, a
    /// description longer than 255, a dimension larger than 255 or a record larger than
    /// 65535 bytes.
    pub fn to_intel_bytes(&self) -> Result<Vec<u8>, String> {
        self.to_bytes(Processor::Intel)
    }

    /// Encodes the section with the numbers of processor `pr` (see
    /// [`Parameters::to_intel_bytes`]).
    pub fn to_bytes(&self, pr: Processor) -> Result<Vec<u8>, String> {
        let mut out = vec![0x01, 0x50, 0, pr.code()];
        let mut record_offsets: Vec<usize> = Vec::new();
        let check_name = |n: &str| -> Result<(), String> {
            if n.is_empty() || n.len() > 127 {
                Err(format!(
                    "parameter or group name {n:?} must be 1 to 127 bytes"
                ))
            } else {
                Ok(())
            }
        };
        fn desc(d: &str) -> &[u8] {
            &d.as_bytes()[..d.len().min(255)]
        }
        for g in self.groups.iter().filter(|g| !g.name.is_empty()) {
            check_name(&g.name)?;
            let len = g.name.len() as i8;
            out.push(if g.locked { -len } else { len } as u8);
            out.push((-(g.id as i8)) as u8);
            out.extend_from_slice(g.name.as_bytes());
            record_offsets.push(out.len());
            let d = desc(&g.description);
            out.extend_from_slice(&pr.i16_bytes((3 + d.len()) as u16 as i16));
            out.push(d.len() as u8);
            out.extend_from_slice(d);
            for p in &g.parameters {
                check_name(&p.name)?;
                if p.dimensions.len() > 255 || p.dimensions.iter().any(|&d| d > 255) {
                    return Err(format!(
                        "{}:{} has dimensions {:?} (at most 255 each)",
                        g.name, p.name, p.dimensions
                    ));
                }
                let expected: usize = p.dimensions.iter().product();
                if expected != p.data.len() {
                    return Err(format!(
                        "{}:{} has {} values for dimensions {:?}",
                        g.name,
                        p.name,
                        p.data.len(),
                        p.dimensions
                    ));
                }
                if p.encoded_len() > 65535 {
                    return Err(format!("{}:{} is larger than 65535 bytes", g.name, p.name));
                }
                let len = p.name.len() as i8;
                out.push(if p.locked { -len } else { len } as u8);
                out.push(g.id);
                out.extend_from_slice(p.name.as_bytes());
                record_offsets.push(out.len());
                let start = out.len();
                out.extend_from_slice(&[0, 0]);
                out.push(p.data.type_code() as u8);
                out.push(p.dimensions.len() as u8);
                out.extend(p.dimensions.iter().map(|&d| d as u8));
                match &p.data {
                    ParamData::Char(v) | ParamData::Byte(v) => out.extend_from_slice(v),
                    ParamData::Int(v) => v.iter().for_each(|x| out.extend(pr.i16_bytes(*x))),
                    ParamData::Float(v) => v.iter().for_each(|x| out.extend(pr.f32_bytes(*x))),
                }
                let d = desc(&p.description);
                out.push(d.len() as u8);
                out.extend_from_slice(d);
                let off = (out.len() - start) as u16;
                out[start..start + 2].copy_from_slice(&pr.i16_bytes(off as i16));
            }
        }
        // The last record points to a terminating zero name length (two zero bytes), which
        // every reader takes as the end of the section.
        out.extend_from_slice(&[0, 0]);
        let blocks = out.len().div_ceil(512);
        if blocks > 255 {
            return Err(format!(
                "the parameter section needs {blocks} blocks (at most 255)"
            ));
        }
        out.resize(blocks * 512, 0);
        out[2] = blocks as u8;
        Ok(out)
    }
}

/// Bounded reads inside one record.
struct Cursor<'a, 'n> {
    bytes: &'a [u8],
    pos: usize,
    name: &'n str,
}

impl<'a> Cursor<'a, '_> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], ParseError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or_else(|| ParseError {
                offset: self.pos,
                message: format!("{what} of {:?} runs past the end of the file", self.name),
            })?;
        let s = &self.bytes[self.pos..end];
        self.pos = end;
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Parameters {
        let mut ps = Parameters::default();
        let g = ps.group_mut("POINT");
        g.set(Parameter::int("USED", 2));
        g.set(Parameter::strings("LABELS", &["LASI", "RASI  "]));
        g.set(Parameter::float("SCALE", -0.1));
        g.set(Parameter::new("EMPTY", vec![0], ParamData::Float(vec![])));
        let g = ps.group_mut("EVENT");
        g.set(Parameter::floats(
            "TIMES",
            vec![2, 2],
            vec![0.0, 1.5, 1.0, 0.25],
        ));
        ps
    }

    #[test]
    fn parameters_round_trip_through_bytes() {
        let ps = sample();
        let bytes = ps.to_intel_bytes().unwrap();
        assert_eq!(bytes.len() % 512, 0);
        assert_eq!(bytes[2] as usize, bytes.len() / 512);
        let back = Parameters::parse(&bytes, 4, bytes.len(), Processor::Intel).unwrap();
        assert_eq!(back, ps);
        assert_eq!(back.get_ints("POINT", "USED"), Some(vec![2]));
        assert_eq!(
            back.get_strings("POINT", "LABELS"),
            Some(vec!["LASI".to_string(), "RASI".to_string()])
        );
        assert_eq!(back.get_floats("POINT", "EMPTY"), Some(vec![]));
        assert_eq!(back.get_floats("event", "times").unwrap()[1], 1.5);
        assert_eq!(back.get("POINT", "UNITS"), None);
    }

    #[test]
    fn zero_dimension_and_scalar_parameters() {
        let scalar = Parameter::new("C", vec![], ParamData::Char(b"X".to_vec()));
        assert_eq!(scalar.strings_value(), Some(vec!["X".to_string()]));
        let empty = Parameter::new("C", vec![0, 3], ParamData::Char(vec![]));
        assert_eq!(empty.strings_value(), Some(vec![]));
        let zero_int = Parameter::new("I", vec![0], ParamData::Int(vec![]));
        assert_eq!(zero_int.count_value(), None);
        // Counts above 32767 are stored as negative int16.
        assert_eq!(Parameter::int("FRAMES", -25536).count_value(), Some(40000));
        assert_eq!(
            Parameter::float("FRAMES", 200000.0).count_value(),
            Some(200000)
        );
    }

    #[test]
    fn truncated_or_backward_sections_are_errors() {
        let bytes = sample().to_intel_bytes().unwrap();
        let cut = &bytes[..40];
        assert!(Parameters::parse(cut, 4, cut.len(), Processor::Intel).is_err());
        // A record pointing inside itself (its next record overlapping its contents).
        let mut looped = bytes.clone();
        let name_len = looped[4] as usize;
        looped[4 + 2 + name_len] = 2;
        looped[4 + 2 + name_len + 1] = 0;
        let e = Parameters::parse(&looped, 4, looped.len(), Processor::Intel).unwrap_err();
        assert!(e.message.contains("inside it"), "{}", e.message);
        // A pointer beyond the section ends it (as SGI writers leave their last record).
        let mut far = bytes.clone();
        far[4 + 2 + name_len] = 0xFE;
        far[4 + 2 + name_len + 1] = 0xFF;
        let ps = Parameters::parse(&far, 4, far.len(), Processor::Intel).unwrap();
        assert_eq!(ps.groups.len(), 1);
        assert!(ps.groups[0].parameters.is_empty());
    }

    #[test]
    fn big_endian_parameters() {
        // One group "G" (id 1) and one int parameter "N" = 0x0102, written big-endian.
        let mut b = vec![1u8, 0xFF, b'G', 0, 3, 0];
        b.extend_from_slice(&[1, 1, b'N', 0, 7, 2, 0, 0x01, 0x02, 0]);
        b.extend_from_slice(&[0, 0]);
        let ps = Parameters::parse(&b, 0, b.len(), Processor::Mips).unwrap();
        assert_eq!(ps.get_ints("G", "N"), Some(vec![0x0102]));
    }
}
