//! Lenient reads of the glTF JSON: the document is a `serde_json::Value`, and each object
//! is read for the fields tbn uses, so that a part it does not use (an animation with a
//! `KHR_animation_pointer` target, a texture whose image comes from an extension, a field
//! of a type a strict parser would refuse) never stops a file from loading.
//!
//! Numbers that name an index or a count may be written as floats (`1.0`), as JSON allows;
//! anything else of the wrong type is an error naming the object and the field.

use serde_json::{Map, Value};

/// One JSON object, with the name it goes by in messages (`accessor 3`).
#[derive(Clone, Copy)]
pub(crate) struct Obj<'a> {
    pub(crate) what: &'a str,
    pub(crate) map: &'a Map<String, Value>,
}

/// The largest integer a JSON number carries exactly in an f64.
const EXACT: f64 = 9_007_199_254_740_992.0;

impl<'a> Obj<'a> {
    /// `value` as an object called `what`.
    pub(crate) fn new(what: &'a str, value: &'a Value) -> Result<Self, String> {
        match value {
            Value::Object(map) => Ok(Obj { what, map }),
            other => Err(format!("{what} is not an object but {}", kind(other))),
        }
    }

    fn field(&self, key: &str, expected: &str, found: &Value) -> String {
        format!("{}: {key} must be {expected}, not {found}", self.what)
    }

    /// A non-negative integer field (an index or a count); `1.0` reads as 1.
    pub(crate) fn uint(&self, key: &str) -> Result<Option<u64>, String> {
        let Some(v) = self.map.get(key) else {
            return Ok(None);
        };
        let n = match v {
            Value::Number(n) => n.as_u64().or_else(|| {
                n.as_f64()
                    .filter(|f| f.fract() == 0.0 && (0.0..=EXACT).contains(f))
                    .map(|f| f as u64)
            }),
            _ => None,
        };
        n.map(Some)
            .ok_or_else(|| self.field(key, "a non-negative integer", v))
    }

    /// An index field, as `usize`.
    pub(crate) fn index(&self, key: &str) -> Result<Option<usize>, String> {
        Ok(match self.uint(key)? {
            None => None,
            Some(n) => {
                Some(usize::try_from(n).map_err(|_| self.field(key, "an index", &self.map[key]))?)
            }
        })
    }

    /// An index field that must be there.
    pub(crate) fn required_index(&self, key: &str) -> Result<usize, String> {
        self.index(key)?
            .ok_or_else(|| format!("{}: {key} is missing", self.what))
    }

    /// A number field.
    pub(crate) fn number(&self, key: &str) -> Result<Option<f64>, String> {
        match self.map.get(key) {
            None => Ok(None),
            Some(Value::Number(n)) => Ok(n.as_f64()),
            Some(v) => Err(self.field(key, "a number", v)),
        }
    }

    /// A string field.
    pub(crate) fn string(&self, key: &str) -> Result<Option<&'a str>, String> {
        match self.map.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(v) => Err(self.field(key, "a string", v)),
        }
    }

    /// A boolean field.
    pub(crate) fn boolean(&self, key: &str) -> Result<Option<bool>, String> {
        match self.map.get(key) {
            None => Ok(None),
            Some(Value::Bool(b)) => Ok(Some(*b)),
            Some(v) => Err(self.field(key, "true or false", v)),
        }
    }

    /// A field of `N` numbers, as f32.
    pub(crate) fn floats<const N: usize>(&self, key: &str) -> Result<Option<[f32; N]>, String> {
        let Some(v) = self.map.get(key) else {
            return Ok(None);
        };
        let bad = || self.field(key, &format!("an array of {N} numbers"), v);
        let list = v.as_array().filter(|a| a.len() == N).ok_or_else(bad)?;
        let mut out = [0.0f32; N];
        for (o, x) in out.iter_mut().zip(list) {
            *o = x.as_f64().ok_or_else(bad)? as f32;
        }
        Ok(Some(out))
    }

    /// An array field (empty when absent).
    pub(crate) fn list(&self, key: &str) -> Result<&'a [Value], String> {
        match self.map.get(key) {
            None => Ok(&[]),
            Some(Value::Array(a)) => Ok(a),
            Some(v) => Err(self.field(key, "an array", v)),
        }
    }

    /// An object field, called `what` in messages.
    pub(crate) fn object(&self, key: &str, what: &'a str) -> Result<Option<Obj<'a>>, String> {
        self.map.get(key).map(|v| Obj::new(what, v)).transpose()
    }

    /// The extension object `extensions.name`, if there is one.
    pub(crate) fn extension(&self, name: &str) -> Option<&'a Value> {
        self.map.get("extensions")?.as_object()?.get(name)
    }
}

/// What a JSON value is, for messages.
fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// The top-level array `key` of the document (empty when absent).
pub(crate) fn top<'a>(root: &'a Map<String, Value>, key: &str) -> Result<&'a [Value], String> {
    match root.get(key) {
        None => Ok(&[]),
        Some(Value::Array(a)) => Ok(a),
        Some(v) => Err(format!("the document's {key} is {}, not an array", kind(v))),
    }
}

/// Element `i` of the top-level array `key`, as an object called `what`.
pub(crate) fn element<'a>(
    root: &'a Map<String, Value>,
    key: &str,
    i: usize,
    what: &'a str,
) -> Result<Obj<'a>, String> {
    let list = top(root, key)?;
    let v = list
        .get(i)
        .ok_or_else(|| format!("{what} does not exist: there are {} {key}", list.len()))?;
    Obj::new(what, v)
}

/// Strings of the top-level array `key` (`extensionsUsed`, `extensionsRequired`).
pub(crate) fn strings<'a>(root: &'a Map<String, Value>, key: &str) -> Vec<&'a str> {
    root.get(key)
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obj(json: &str) -> Value {
        serde_json::from_str(json).expect("json")
    }

    #[test]
    fn integers_may_be_written_as_floats_but_not_as_fractions() {
        let v = obj(r#"{"count": 3.0, "index": 2, "bad": 1.5, "neg": -1, "s": "x"}"#);
        let o = Obj::new("accessor 0", &v).expect("object");
        assert_eq!(o.uint("count"), Ok(Some(3)));
        assert_eq!(o.index("index"), Ok(Some(2)));
        assert_eq!(o.index("absent"), Ok(None));
        let e = o.uint("bad").unwrap_err();
        assert!(
            e.contains("accessor 0: bad must be a non-negative integer"),
            "{e}"
        );
        assert!(o.uint("neg").is_err());
        assert!(o.uint("s").is_err());
        assert_eq!(o.string("s"), Ok(Some("x")));
        assert!(o.string("count").is_err());
    }

    #[test]
    fn arrays_of_numbers_have_their_length() {
        let v = obj(r#"{"offset": [0.5, 1], "scale": [1], "rot": 0.3}"#);
        let o = Obj::new("t", &v).expect("object");
        assert_eq!(o.floats::<2>("offset"), Ok(Some([0.5, 1.0])));
        assert!(o.floats::<2>("scale").is_err());
        assert_eq!(o.number("rot"), Ok(Some(0.3)));
        assert!(Obj::new("x", &obj("[1]")).is_err());
    }
}
