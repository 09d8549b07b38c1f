//! The fields of a `sensor_msgs/PointCloud2` the reducer reads ([`CloudInput`]) and where x,
//! y, z are in a point ([`layout`]: the sizes checked, the problem named by its field).

/// `sensor_msgs/PointField` datatypes (the ROS side checks they match).
pub const POINT_FIELD_FLOAT32: u8 = 7;
pub const POINT_FIELD_FLOAT64: u8 = 8;

/// One `sensor_msgs/PointField`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CloudField<'a> {
    pub name: &'a str,
    /// Bytes from the start of a point.
    pub offset: u32,
    pub datatype: u8,
    pub count: u32,
}

/// One `sensor_msgs/PointCloud2` as the plain values the reducer reads (`src/node/cloud.rs`
/// copies them from the message).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CloudInput<'a> {
    /// `header.frame_id`.
    pub frame_id: &'a str,
    /// `header.stamp` (s); 0: unset (the newest transforms place it).
    pub stamp_s: f64,
    pub height: u32,
    pub width: u32,
    pub point_step: u32,
    pub row_step: u32,
    pub is_bigendian: bool,
    pub is_dense: bool,
    pub fields: &'a [CloudField<'a>],
    pub data: &'a [u8],
}

/// Where x, y and z are in a point, and how they are read.
#[derive(Clone, Copy, Debug)]
pub(super) struct Layout {
    offsets: [usize; 3],
    float64: [bool; 3],
    big_endian: bool,
}

impl Layout {
    #[inline]
    pub(super) fn read(&self, point: &[u8]) -> [f64; 3] {
        std::array::from_fn(|k| {
            let o = self.offsets[k];
            if self.float64[k] {
                let b: [u8; 8] = point[o..o + 8].try_into().unwrap_or_default();
                if self.big_endian {
                    f64::from_be_bytes(b)
                } else {
                    f64::from_le_bytes(b)
                }
            } else {
                let b: [u8; 4] = point[o..o + 4].try_into().unwrap_or_default();
                f64::from(if self.big_endian { f32::from_be_bytes(b) } else { f32::from_le_bytes(b) })
            }
        })
    }
}

/// The name of a `sensor_msgs/PointField` datatype.
fn datatype_name(datatype: u8) -> &'static str {
    match datatype {
        1 => "INT8",
        2 => "UINT8",
        3 => "INT16",
        4 => "UINT16",
        5 => "INT32",
        6 => "UINT32",
        7 => "FLOAT32",
        8 => "FLOAT64",
        _ => "not a PointField type",
    }
}

/// The layout of x, y, z in `cloud`, and its sizes checked: or the problem, naming the field.
pub(super) fn layout(cloud: &CloudInput<'_>) -> Result<Layout, String> {
    let mut offsets = [0; 3];
    let mut float64 = [false; 3];
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let Some(f) = cloud.fields.iter().find(|f| f.name == *axis) else {
            let names: Vec<&str> = cloud.fields.iter().map(|f| f.name).collect();
            return Err(format!(
                "fields: no `{axis}` field (the cloud has [{}]): x, y, z are needed",
                names.join(", ")
            ));
        };
        if !matches!(f.datatype, POINT_FIELD_FLOAT32 | POINT_FIELD_FLOAT64) {
            return Err(format!(
                "fields: `{axis}` has datatype {} ({}): x, y, z must be FLOAT32 ({POINT_FIELD_FLOAT32}) or FLOAT64 ({POINT_FIELD_FLOAT64})",
                f.datatype,
                datatype_name(f.datatype)
            ));
        }
        if f.count != 1 {
            return Err(format!("fields: `{axis}` has count {}: x, y, z must have count 1", f.count));
        }
        let size = if f.datatype == POINT_FIELD_FLOAT64 { 8 } else { 4 };
        if u64::from(f.offset) + size > u64::from(cloud.point_step) {
            return Err(format!(
                "fields: `{axis}` at offset {} ({size} bytes) ends beyond point_step {}",
                f.offset, cloud.point_step
            ));
        }
        offsets[k] = f.offset as usize;
        float64[k] = f.datatype == POINT_FIELD_FLOAT64;
    }
    let row = u64::from(cloud.width) * u64::from(cloud.point_step);
    if u64::from(cloud.row_step) < row {
        return Err(format!(
            "row_step is {}: less than width {} * point_step {} = {row}",
            cloud.row_step, cloud.width, cloud.point_step
        ));
    }
    let expected = u64::from(cloud.height) * u64::from(cloud.row_step);
    if cloud.data.len() as u64 != expected {
        return Err(format!(
            "data has {} bytes: height {} * row_step {} = {expected} expected",
            cloud.data.len(),
            cloud.height,
            cloud.row_step
        ));
    }
    Ok(Layout { offsets, float64, big_endian: cloud.is_bigendian })
}
