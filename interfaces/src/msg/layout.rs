//! The ROS layout (field names and ROS types, in order) of a message struct, read from its
//! serde `Serialize` implementation, i.e. from exactly what goes on the wire.
//!
//! ```
//! use epuck_interfaces::msg::{layout, geometry_msgs::PoseWithCovariance};
//! let fields = layout::fields(&PoseWithCovariance::default()).unwrap();
//! assert_eq!(fields[0].ros_type, "geometry_msgs/Pose");
//! assert_eq!(fields[1].ros_type, "float64[36]");
//! ```
//!
//! Type names follow the `.msg` syntax: primitives (`float64`, `uint8`, `string`, ...),
//! `pkg/Type` for nested messages (known by their Rust name from
//! [`TYPE_NAMES`](super::TYPE_NAMES)), `T[]` for sequences and `T[N]` for fixed arrays. The
//! element type of a sequence is read from its first element, so a sample must have at
//! least one element in every sequence ([`fields`] fails on an empty one rather than
//! guess).

use std::fmt;

use serde::ser::{self, Serialize};

/// One field of a message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    pub name: &'static str,
    /// The field's type in `.msg` syntax, e.g. `float64`, `std_msgs/Header`, `float64[36]`.
    pub ros_type: String,
}

/// Why a value has no ROS layout.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LayoutError(String);

impl fmt::Display for LayoutError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for LayoutError {}

impl ser::Error for LayoutError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Self(msg.to_string())
    }
}

/// The fields of the message struct `sample`, in wire order.
pub fn fields<T: Serialize + ?Sized>(sample: &T) -> Result<Vec<Field>, LayoutError> {
    match sample.serialize(TypeOf)? {
        Ty {
            fields: Some(fields),
            ..
        } => Ok(fields),
        Ty { name, .. } => Err(LayoutError(format!("a {name} is not a message struct"))),
    }
}

/// The ROS type name (`pkg/Type`, or a primitive) of `sample`.
pub fn ros_type<T: Serialize + ?Sized>(sample: &T) -> Result<String, LayoutError> {
    Ok(sample.serialize(TypeOf)?.name)
}

/// A value's type: its name and, for a message struct, its fields.
struct Ty {
    name: String,
    fields: Option<Vec<Field>>,
}

impl Ty {
    fn primitive(name: &str) -> Self {
        Self {
            name: name.to_string(),
            fields: None,
        }
    }
}

struct TypeOf;

fn unsupported(what: &str) -> LayoutError {
    LayoutError(format!("{what} has no ROS message equivalent"))
}

impl ser::Serializer for TypeOf {
    type Ok = Ty;
    type Error = LayoutError;
    type SerializeSeq = Elements;
    type SerializeTuple = Elements;
    type SerializeTupleStruct = ser::Impossible<Ty, LayoutError>;
    type SerializeTupleVariant = ser::Impossible<Ty, LayoutError>;
    type SerializeMap = ser::Impossible<Ty, LayoutError>;
    type SerializeStruct = Fields;
    type SerializeStructVariant = ser::Impossible<Ty, LayoutError>;

    fn serialize_bool(self, _: bool) -> Result<Ty, LayoutError> {
        Ok(Ty::primitive("bool"))
    }
    fn serialize_i8(self, _: i8) -> Result<Ty, LayoutError> {
        Ok(Ty::primitive("int8"))
    }
    fn serialize_i16(self, _: i16) -> Result<Ty, LayoutError> {
        Ok(Ty::primitive("int16"))
    }
    fn serialize_i32(self, _: i32) -> Result<Ty, LayoutError> {
        Ok(Ty::primitive("int32"))
    }
    fn serialize_i64(self, _: i64) -> Result<Ty, LayoutError> {
        Ok(Ty::primitive("int64"))
    }
    fn serialize_u8(self, _: u8) -> Result<Ty, LayoutError> {
        Ok(Ty::primitive("uint8"))
    }
    fn serialize_u16(self, _: u16) -> Result<Ty, LayoutError> {
        Ok(Ty::primitive("uint16"))
    }
    fn serialize_u32(self, _: u32) -> Result<Ty, LayoutError> {
        Ok(Ty::primitive("uint32"))
    }
    fn serialize_u64(self, _: u64) -> Result<Ty, LayoutError> {
        Ok(Ty::primitive("uint64"))
    }
    fn serialize_f32(self, _: f32) -> Result<Ty, LayoutError> {
        Ok(Ty::primitive("float32"))
    }
    fn serialize_f64(self, _: f64) -> Result<Ty, LayoutError> {
        Ok(Ty::primitive("float64"))
    }
    fn serialize_char(self, _: char) -> Result<Ty, LayoutError> {
        Err(unsupported("a Rust char"))
    }
    fn serialize_str(self, _: &str) -> Result<Ty, LayoutError> {
        Ok(Ty::primitive("string"))
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<Ty, LayoutError> {
        Ok(Ty::primitive("uint8[]"))
    }
    fn serialize_none(self) -> Result<Ty, LayoutError> {
        Err(unsupported("an Option"))
    }
    fn serialize_some<T: Serialize + ?Sized>(self, _: &T) -> Result<Ty, LayoutError> {
        Err(unsupported("an Option"))
    }
    fn serialize_unit(self) -> Result<Ty, LayoutError> {
        Err(unsupported("()"))
    }
    fn serialize_unit_struct(self, name: &'static str) -> Result<Ty, LayoutError> {
        Err(unsupported(&format!("unit struct {name}")))
    }
    fn serialize_unit_variant(
        self,
        name: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<Ty, LayoutError> {
        Err(unsupported(&format!("enum {name}")))
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        value: &T,
    ) -> Result<Ty, LayoutError> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        name: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<Ty, LayoutError> {
        Err(unsupported(&format!("enum {name}")))
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Elements, LayoutError> {
        Ok(Elements {
            fixed_len: None,
            element: None,
            count: 0,
        })
    }
    fn serialize_tuple(self, len: usize) -> Result<Elements, LayoutError> {
        Ok(Elements {
            fixed_len: Some(len),
            element: None,
            count: 0,
        })
    }
    fn serialize_tuple_struct(
        self,
        name: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleStruct, LayoutError> {
        Err(unsupported(&format!("tuple struct {name}")))
    }
    fn serialize_tuple_variant(
        self,
        name: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, LayoutError> {
        Err(unsupported(&format!("enum {name}")))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, LayoutError> {
        Err(unsupported("a map"))
    }
    fn serialize_struct(self, name: &'static str, len: usize) -> Result<Fields, LayoutError> {
        let (package, _) = super::find_type(name).ok_or_else(|| {
            LayoutError(format!(
                "{name} is not a message type of epuck_interfaces::msg"
            ))
        })?;
        Ok(Fields {
            name: format!("{package}/{name}"),
            fields: Vec::with_capacity(len),
        })
    }
    fn serialize_struct_variant(
        self,
        name: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, LayoutError> {
        Err(unsupported(&format!("enum {name}")))
    }
}

/// The elements of a sequence (`fixed_len: None`) or a fixed array.
struct Elements {
    fixed_len: Option<usize>,
    element: Option<String>,
    count: usize,
}

impl Elements {
    fn element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), LayoutError> {
        let name = value.serialize(TypeOf)?.name;
        match &self.element {
            Some(seen) if *seen != name => {
                return Err(LayoutError(format!(
                    "mixed element types {seen} and {name} in one array"
                )));
            }
            Some(_) => {}
            None => self.element = Some(name),
        }
        self.count += 1;
        Ok(())
    }

    fn finish(self) -> Result<Ty, LayoutError> {
        let element = self.element.ok_or_else(|| {
            LayoutError(
                "cannot tell the element type of an empty sequence or array: \
                 give a sample with at least one element"
                    .to_string(),
            )
        })?;
        let name = match self.fixed_len {
            None => format!("{element}[]"),
            Some(len) if len == self.count => format!("{element}[{len}]"),
            Some(len) => {
                return Err(LayoutError(format!(
                    "array announced {len} elements but had {}",
                    self.count
                )));
            }
        };
        Ok(Ty { name, fields: None })
    }
}

impl ser::SerializeSeq for Elements {
    type Ok = Ty;
    type Error = LayoutError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), LayoutError> {
        self.element(value)
    }
    fn end(self) -> Result<Ty, LayoutError> {
        self.finish()
    }
}

impl ser::SerializeTuple for Elements {
    type Ok = Ty;
    type Error = LayoutError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), LayoutError> {
        self.element(value)
    }
    fn end(self) -> Result<Ty, LayoutError> {
        self.finish()
    }
}

/// The fields of a message struct.
struct Fields {
    name: String,
    fields: Vec<Field>,
}

impl ser::SerializeStruct for Fields {
    type Ok = Ty;
    type Error = LayoutError;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), LayoutError> {
        let ros_type = value
            .serialize(TypeOf)
            .map_err(|e| LayoutError(format!("{}.{key}: {e}", self.name)))?
            .name;
        self.fields.push(Field {
            name: key,
            ros_type,
        });
        Ok(())
    }
    fn skip_field(&mut self, key: &'static str) -> Result<(), LayoutError> {
        Err(LayoutError(format!(
            "{}.{key} is skipped by serde: a message must serialise every field",
            self.name
        )))
    }
    fn end(self) -> Result<Ty, LayoutError> {
        Ok(Ty {
            name: self.name,
            fields: Some(self.fields),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::{epuck::ParticleState, sensor_msgs::Range, std_msgs::Header};

    fn names_and_types(fields: &[Field]) -> Vec<(&str, &str)> {
        fields
            .iter()
            .map(|f| (f.name, f.ros_type.as_str()))
            .collect()
    }

    #[test]
    fn describes_nested_sequences_and_primitives() {
        let header = fields(&Header::default()).unwrap();
        assert_eq!(
            names_and_types(&header),
            [("stamp", "builtin_interfaces/Time"), ("frame_id", "string")]
        );
        let range = fields(&Range::default()).unwrap();
        assert_eq!(range[1].ros_type, "uint8");
        assert_eq!(range[2].ros_type, "float32");
        let state = ParticleState {
            personal_best: vec![0.5],
            evaluated_position: vec![0.5],
            ..Default::default()
        };
        assert_eq!(fields(&state).unwrap()[2].ros_type, "float64[]");
    }

    #[test]
    fn refuses_what_it_cannot_tell() {
        assert!(fields(&ParticleState::default()).is_err(), "empty sequence");
        assert!(fields(&1.0f64).is_err(), "not a struct");
        #[derive(serde::Serialize)]
        struct Unknown {
            a: f64,
        }
        assert!(fields(&Unknown { a: 1.0 }).is_err());
        assert_eq!(ros_type(&vec![Some(1.0)]).map_err(|_| ()), Err(()));
        assert_eq!(ros_type(&[1u32, 2, 3]).unwrap(), "uint32[3]");
    }
}
