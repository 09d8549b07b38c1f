//! Decodes serialized ROS 1 messages from their text definition, as a rosbag stores it in each
//! connection record (the full definition with every nested type after `MSG: pkg/Type`
//! separators), without generated types: so `bench_report` reads any bag, whatever version
//! of the project's messages recorded it, and finds fields by name.

use std::collections::HashMap;
use std::fmt;

/// A decoded field value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Bool(bool),
    Int(i64),
    UInt(u64),
    Float(f64),
    Str(String),
    /// `time` or `duration`, in seconds.
    Time(f64),
    Array(Vec<Value>),
    Msg(Vec<(String, Value)>),
}

impl Value {
    /// Field `path` ("header.stamp", "position.x") of a message value.
    pub fn get(&self, path: &str) -> Option<&Value> {
        let mut v = self;
        for name in path.split('.') {
            match v {
                Value::Msg(fields) => v = &fields.iter().find(|(n, _)| n == name)?.1,
                _ => return None,
            }
        }
        Some(v)
    }

    /// A number (any numeric, bool or time value) as f64.
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Bool(b) => Some(b as u8 as f64),
            Value::Int(i) => Some(i as f64),
            Value::UInt(u) => Some(u as f64),
            Value::Float(f) | Value::Time(f) => Some(f),
            _ => None,
        }
    }

    /// Field `path` as f64.
    pub fn f64_at(&self, path: &str) -> Option<f64> {
        self.get(path)?.as_f64()
    }

    /// Field `path` as an array of f64.
    pub fn f64s_at(&self, path: &str) -> Option<Vec<f64>> {
        match self.get(path)? {
            Value::Array(items) => items.iter().map(Value::as_f64).collect(),
            _ => None,
        }
    }

    /// Field `path` as an array of strings.
    pub fn strs_at(&self, path: &str) -> Option<Vec<String>> {
        match self.get(path)? {
            Value::Array(items) => items
                .iter()
                .map(|v| match v {
                    Value::Str(s) => Some(s.clone()),
                    _ => None,
                })
                .collect(),
            _ => None,
        }
    }

    /// Field `path` as a list of values.
    pub fn items_at(&self, path: &str) -> Option<&[Value]> {
        match self.get(path)? {
            Value::Array(items) => Some(items),
            _ => None,
        }
    }
}

/// A definition that cannot be parsed or bytes that do not fit it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecodeError(pub String);

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for DecodeError {}

#[derive(Debug, Clone, PartialEq)]
enum Len {
    One,
    Dynamic,
    Fixed(usize),
}

#[derive(Debug, Clone, PartialEq)]
struct Field {
    name: String,
    ty: String,
    len: Len,
}

/// A message type with every nested type it uses, parsed from a definition text.
#[derive(Debug, Clone)]
pub struct Schema {
    root: Vec<Field>,
    /// Nested types by full name (`pkg/Type`).
    types: HashMap<String, Vec<Field>>,
    /// Package of each type, to resolve short names (`Point` in geometry_msgs).
    package_of: HashMap<String, String>,
    root_package: String,
}

fn parse_fields(text: &str, type_name: &str) -> Result<Vec<Field>, DecodeError> {
    let mut fields = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let mut parts = line.split_whitespace();
        let (Some(ty), Some(rest)) = (parts.next(), parts.next()) else {
            return Err(DecodeError(format!("{type_name}: definition line {}: `{raw}` has no field name", n + 1)));
        };
        // Constants (`int8 AUTO=2`, `string S = a`) are not serialized.
        if rest.contains('=') || line[ty.len()..].trim_start().split_whitespace().nth(1).is_some_and(|w| w.starts_with('=')) {
            continue;
        }
        let (base, len) = match ty.find('[') {
            None => (ty, Len::One),
            Some(i) => {
                let inner = &ty[i + 1..ty.len() - 1];
                let len = if inner.is_empty() {
                    Len::Dynamic
                } else {
                    Len::Fixed(inner.parse().map_err(|_| {
                        DecodeError(format!("{type_name}: definition line {}: bad array size in `{ty}`", n + 1))
                    })?)
                };
                (&ty[..i], len)
            }
        };
        fields.push(Field { name: rest.to_string(), ty: base.to_string(), len });
    }
    Ok(fields)
}

impl Schema {
    /// Parses the definition of `type_name` (`pkg/Type`) as a bag's connection record holds it.
    pub fn parse(type_name: &str, definition: &str) -> Result<Self, DecodeError> {
        let root_package = type_name.split('/').next().unwrap_or("").to_string();
        let mut sections = Vec::new();
        let mut current = (type_name.to_string(), String::new());
        for line in definition.lines() {
            if line.starts_with("==========") {
                sections.push(std::mem::take(&mut current));
                continue;
            }
            if let Some(name) = line.strip_prefix("MSG: ") {
                current.0 = name.trim().to_string();
                continue;
            }
            current.1.push_str(line);
            current.1.push('\n');
        }
        sections.push(current);
        let mut types = HashMap::new();
        let mut package_of = HashMap::new();
        let mut root = Vec::new();
        for (i, (name, text)) in sections.iter().enumerate() {
            let fields = parse_fields(text, name)?;
            if i == 0 {
                root = fields;
            } else {
                let pkg = name.split('/').next().unwrap_or("").to_string();
                package_of.insert(name.clone(), pkg);
                types.insert(name.clone(), fields);
            }
        }
        Ok(Self { root, types, package_of, root_package })
    }

    fn resolve<'a>(&'a self, ty: &str, package: &str) -> Result<(&'a [Field], String), DecodeError> {
        let full = if ty == "Header" {
            "std_msgs/Header".to_string()
        } else if ty.contains('/') {
            ty.to_string()
        } else {
            format!("{package}/{ty}")
        };
        let fields = self
            .types
            .get(&full)
            .or_else(|| {
                // A short name from another package: unique match on the type part.
                let mut hits = self.types.iter().filter(|(k, _)| k.rsplit('/').next() == Some(ty));
                let first = hits.next();
                if hits.next().is_none() { first.map(|(_, v)| v) } else { None }
            })
            .ok_or_else(|| DecodeError(format!("type `{ty}` is used but not defined")))?;
        let pkg = self.package_of.get(&full).cloned().unwrap_or_else(|| package.to_string());
        Ok((fields, pkg))
    }

    /// Decodes one serialized message (the bytes of a bag's message data record).
    pub fn decode(&self, bytes: &[u8]) -> Result<Value, DecodeError> {
        let mut r = Reader { bytes, pos: 0 };
        let v = self.decode_fields(&self.root, &self.root_package, &mut r)?;
        if r.pos != bytes.len() {
            return Err(DecodeError(format!("{} bytes left after the message", bytes.len() - r.pos)));
        }
        Ok(v)
    }

    fn decode_fields(&self, fields: &[Field], package: &str, r: &mut Reader<'_>) -> Result<Value, DecodeError> {
        let mut out = Vec::with_capacity(fields.len());
        for f in fields {
            let v = match f.len {
                Len::One => self.decode_one(&f.ty, package, r)?,
                Len::Dynamic => {
                    let n = r.u32()? as usize;
                    self.decode_array(&f.ty, n, package, r)?
                }
                Len::Fixed(n) => self.decode_array(&f.ty, n, package, r)?,
            };
            out.push((f.name.clone(), v));
        }
        Ok(Value::Msg(out))
    }

    fn decode_array(&self, ty: &str, n: usize, package: &str, r: &mut Reader<'_>) -> Result<Value, DecodeError> {
        if n > r.bytes.len() - r.pos && !matches!(ty, "string") {
            // Every element takes at least a byte (except empty nested messages, not used here).
            return Err(DecodeError(format!("array of {n} `{ty}` is longer than the message")));
        }
        (0..n).map(|_| self.decode_one(ty, package, r)).collect::<Result<_, _>>().map(Value::Array)
    }

    fn decode_one(&self, ty: &str, package: &str, r: &mut Reader<'_>) -> Result<Value, DecodeError> {
        Ok(match ty {
            "bool" => Value::Bool(r.take(1)?[0] != 0),
            "int8" | "byte" => Value::Int(r.take(1)?[0] as i8 as i64),
            "uint8" | "char" => Value::UInt(r.take(1)?[0] as u64),
            "int16" => Value::Int(i16::from_le_bytes(r.array()?) as i64),
            "uint16" => Value::UInt(u16::from_le_bytes(r.array()?) as u64),
            "int32" => Value::Int(i32::from_le_bytes(r.array()?) as i64),
            "uint32" => Value::UInt(r.u32()? as u64),
            "int64" => Value::Int(i64::from_le_bytes(r.array()?)),
            "uint64" => Value::UInt(u64::from_le_bytes(r.array()?)),
            "float32" => Value::Float(f32::from_le_bytes(r.array()?) as f64),
            "float64" => Value::Float(f64::from_le_bytes(r.array()?)),
            "string" => {
                let n = r.u32()? as usize;
                Value::Str(String::from_utf8_lossy(r.take(n)?).into_owned())
            }
            "time" => Value::Time(r.u32()? as f64 + r.u32()? as f64 * 1e-9),
            "duration" => {
                let s = i32::from_le_bytes(r.array()?);
                let ns = i32::from_le_bytes(r.array()?);
                Value::Time(s as f64 + ns as f64 * 1e-9)
            }
            _ => {
                let (fields, pkg) = self.resolve(ty, package)?;
                self.decode_fields(fields, &pkg, r)?
            }
        })
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        if self.bytes.len() - self.pos < n {
            return Err(DecodeError(format!("message ends at byte {} but {n} more were expected", self.bytes.len())));
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        Ok(self.take(N)?.try_into().expect("take returns N bytes"))
    }

    fn u32(&mut self) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.array()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STAMPED: &str = "# a comment\nint8 MODE_A=1\nHeader header\nPoint[] points\nfloat64[3] gains\nstring name\nduration d\n\
================================================================================\n\
MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n\
================================================================================\n\
MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n";

    fn encode() -> Vec<u8> {
        let mut b = Vec::new();
        b.extend(7u32.to_le_bytes());
        b.extend(12u32.to_le_bytes());
        b.extend(500_000_000u32.to_le_bytes());
        b.extend(4u32.to_le_bytes());
        b.extend(b"base");
        b.extend(2u32.to_le_bytes());
        for v in [0.1f64, 0.2, 0.3, 1.0, 2.0, 3.0] {
            b.extend(v.to_le_bytes());
        }
        for v in [2.0f64, 3.25, 0.05] {
            b.extend(v.to_le_bytes());
        }
        b.extend(3u32.to_le_bytes());
        b.extend(b"abc");
        b.extend((-1i32).to_le_bytes());
        b.extend(500_000_000i32.to_le_bytes());
        b
    }

    #[test]
    fn decodes_nested_arrays_headers_and_skips_constants() {
        let s = Schema::parse("pkg/Stamped", STAMPED).unwrap();
        let v = s.decode(&encode()).unwrap();
        assert_eq!(v.f64_at("header.seq"), Some(7.0));
        assert_eq!(v.f64_at("header.stamp"), Some(12.5));
        assert_eq!(v.get("header.frame_id"), Some(&Value::Str("base".into())));
        let pts = v.items_at("points").unwrap();
        assert_eq!(pts.len(), 2);
        assert_eq!(pts[1].f64_at("y"), Some(2.0));
        assert_eq!(v.f64s_at("gains"), Some(vec![2.0, 3.25, 0.05]));
        assert_eq!(v.f64_at("d"), Some(-0.5));
        assert_eq!(v.get("nope"), None);
    }

    #[test]
    fn short_or_long_bytes_are_errors() {
        let s = Schema::parse("pkg/Stamped", STAMPED).unwrap();
        let b = encode();
        assert!(s.decode(&b[..b.len() - 1]).unwrap_err().0.contains("more were expected"));
        let mut long = b.clone();
        long.push(0);
        assert!(s.decode(&long).unwrap_err().0.contains("1 bytes left"));
    }

    #[test]
    fn undefined_nested_type_is_an_error() {
        let s = Schema::parse("pkg/T", "Missing m\n").unwrap();
        assert!(s.decode(&[]).unwrap_err().0.contains("`Missing` is used but not defined"));
    }
}
