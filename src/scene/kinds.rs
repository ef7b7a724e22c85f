//! Kinds: the open enums of a scene. A part (`Engine(...)`, `BandBrake(...)`), a shift's actuator
//! (`OpenLoop(...)`, `ClutchToClutch(...)`), a scene controller and a channel's dynamics are each
//! written as `Kind(fields...)`, where `Kind` is any name registered for its family, by the core or
//! by a plugin alike. A registered kind is a serde type of its own; this module decodes the text
//! after the name into it with ron's own errors (positions, the field, did-you-mean), exactly as
//! if the kind were a variant of a closed enum.
//!
//! serde's derived code has no way to hand a registry down to a field, so the registry is put in
//! scope for the length of a parse ([`with_kinds`]), as a thread-local; a parse without one ends
//! in an error that says so, never a panic. The text of a kind's body is taken raw from ron (a
//! slice of the source), decoded by the kind's own deserializer, and its errors are moved back to
//! their place in the whole file.
//!
//! A kind also carries its body's JSON Schema (the spec type's [`JsonSchema`]), so that the schema
//! of a scene's open enums is a `oneOf` over the kinds registered in the composition at hand (see
//! [`super::json_schema()`]); it is generated with the registry in scope, as a parse is.

use schemars::{JsonSchema, Schema, SchemaGenerator};
use serde::de::{self, DeserializeOwned, DeserializeSeed, Deserializer, EnumAccess, VariantAccess};
use serde::{Deserialize, Serialize, Serializer};
use std::any::{Any, TypeId};
use std::borrow::Cow;
use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt;
use std::sync::{Arc, Mutex, OnceLock};

/// A family of kinds that scenes name by identifier: each family is one open enum of the scene.
pub trait Family: Send + Sync + 'static {
    /// The object-safe trait every kind of the family implements (`dyn PartSpec`, ...).
    type Spec: ?Sized + Send + Sync + fmt::Debug;
    /// Name of the enum in messages (`PartSpec`), as ron names a closed enum.
    const ENUM: &'static str;
    /// What a kind of this family is, in messages (`part kind`).
    const WHAT: &'static str;
    /// The spec as serde sees it (for writing a scene back).
    fn serialize(spec: &Self::Spec) -> &dyn erased_serde::Serialize;
    /// A copy of the spec.
    fn clone_spec(spec: &Self::Spec) -> Box<Self::Spec>;
}

/// A concrete kind's conversion into its family's trait object (implemented once per family, for
/// every type that implements the family's kind trait). The kind's JSON Schema is its body's, as
/// `#[derive(JsonSchema)]` makes it from the serde attributes and doc comments.
pub trait IntoSpec<F: Family>: DeserializeOwned + JsonSchema + 'static {
    /// The boxed trait object.
    fn into_spec(self) -> Box<F::Spec>;
}

/// How one kind is read: from the RON text of its body and from a JSON value (a scene edited in
/// memory goes through JSON, see [`super::paths`]).
pub struct Kind<F: Family> {
    name: &'static str,
    /// Reads the body from the deserializer the scene is read with (one pass).
    from_erased: ErasedReader<F>,
    from_ron: fn(&str) -> Result<Box<F::Spec>, ron::error::SpannedError>,
    from_json: fn(serde_json::Value) -> Result<Box<F::Spec>, serde_json::Error>,
    /// What serde's derived code says the body looks like (for the generated scene reference).
    shape: fn() -> Shape,
    /// The body's JSON Schema (a `$ref` to its definition in the generator).
    schema: fn(&mut SchemaGenerator) -> Schema,
}

/// A kind's reader of its body from any deserializer.
type ErasedReader<F> = fn(
    &mut dyn erased_serde::Deserializer,
) -> Result<Box<<F as Family>::Spec>, erased_serde::Error>;

impl<F: Family> Clone for Kind<F> {
    fn clone(&self) -> Self {
        Kind { ..*self }
    }
}

impl<F: Family> Kind<F> {
    /// The kind `name`, read as a `T`.
    pub fn of<T: IntoSpec<F>>(name: &'static str) -> Self {
        Kind {
            name,
            from_erased: |d| erased_serde::deserialize::<T>(d).map(T::into_spec),
            from_ron: read_ron::<F, T>,
            from_json: |v| serde_json::from_value::<T>(v).map(T::into_spec),
            shape: shape_of::<T>,
            schema: |g| g.subschema_for::<T>(),
        }
    }

    /// The JSON Schema of the kind's body, as the spec type's `JsonSchema` declares it (its
    /// definition is added to `generator`; what is returned refers to it).
    pub fn body_schema(&self, generator: &mut SchemaGenerator) -> Schema {
        (self.schema)(generator)
    }

    /// The shape of the kind's body, as its `Deserialize` declares it.
    pub fn shape(&self) -> Shape {
        (self.shape)()
    }

    /// The name scenes write.
    pub fn name(&self) -> &'static str {
        self.name
    }
}

/// The wrapper a body is decoded in: `K(<body>)` is read exactly as ron reads the body of a
/// newtype variant (with or without its own parentheses around a struct).
#[derive(Deserialize)]
enum Wrap<T> {
    K(T),
}

/// What precedes the body in the text the kind's reader parses.
const WRAP_PREFIX: &str = "K(";

fn read_ron<F: Family, T: IntoSpec<F>>(
    body: &str,
) -> Result<Box<F::Spec>, ron::error::SpannedError> {
    // A newline before the closing parenthesis: a body that ends in a line comment stays closed.
    let text = format!("{WRAP_PREFIX}{body}\n)");
    super::load::ron_options()
        .from_str::<Wrap<T>>(&text)
        .map(|Wrap::K(t)| t.into_spec())
}

/// The kinds of one family, by name, in registration order.
pub struct Kinds<F: Family> {
    list: Vec<Kind<F>>,
    /// The names, for ron's "expected one of" (it wants a `&'static` list).
    names: &'static [&'static str],
}

impl<F: Family> Clone for Kinds<F> {
    fn clone(&self) -> Self {
        Kinds {
            list: self.list.clone(),
            names: self.names,
        }
    }
}

impl<F: Family> Default for Kinds<F> {
    fn default() -> Self {
        Kinds {
            list: Vec::new(),
            names: &[],
        }
    }
}

impl<F: Family> Kinds<F> {
    /// The kind registered under `name`.
    pub fn get(&self, name: &str) -> Option<&Kind<F>> {
        self.list.iter().find(|k| k.name == name)
    }

    /// The registered names, in registration order.
    pub fn names(&self) -> &'static [&'static str] {
        self.names
    }

    /// The kinds, in registration order.
    pub fn iter(&self) -> impl Iterator<Item = &Kind<F>> {
        self.list.iter()
    }
}

/// What a serde type's derived `Deserialize` asks of its input: the one thing that can be read
/// off a type without a value of it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Shape {
    /// A struct with these field names (in declaration order), under this name.
    Struct(&'static str, &'static [&'static str]),
    /// A newtype struct (`Kind(value)`) of this name.
    Newtype(&'static str),
    /// An enum with these variants.
    Enum(&'static str, &'static [&'static str]),
    /// Something else (a map, a sequence, a scalar, a struct with flattened fields).
    Other,
}

/// The [`Shape`] `T`'s `Deserialize` asks for: it is handed a deserializer that records the
/// first request and then fails.
pub fn shape_of<T: DeserializeOwned>() -> Shape {
    let mut shape = Shape::Other;
    let _ = T::deserialize(ShapeProbe { shape: &mut shape });
    shape
}

/// The deserializer of [`shape_of`].
struct ShapeProbe<'a> {
    shape: &'a mut Shape,
}

impl<'de> Deserializer<'de> for ShapeProbe<'_> {
    type Error = de::value::Error;

    fn deserialize_any<V: de::Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
        Err(de::Error::custom("shape probe"))
    }

    fn deserialize_struct<V: de::Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, Self::Error> {
        *self.shape = Shape::Struct(name, fields);
        Err(de::Error::custom("shape probe"))
    }

    fn deserialize_newtype_struct<V: de::Visitor<'de>>(
        self,
        name: &'static str,
        _: V,
    ) -> Result<V::Value, Self::Error> {
        *self.shape = Shape::Newtype(name);
        Err(de::Error::custom("shape probe"))
    }

    fn deserialize_enum<V: de::Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, Self::Error> {
        *self.shape = Shape::Enum(name, variants);
        Err(de::Error::custom("shape probe"))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct seq tuple tuple_struct map identifier ignored_any
    }
}

/// Every family's kinds: what a parse needs to read a scene's open enums. Cloning shares the
/// families until one is changed.
#[derive(Default, Clone)]
pub struct KindRegistry {
    families: HashMap<TypeId, Arc<dyn Any + Send + Sync>>,
}

impl fmt::Debug for KindRegistry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("KindRegistry")
            .field("families", &self.families.len())
            .finish()
    }
}

impl KindRegistry {
    /// Adds a kind to its family; a later kind of the same name replaces the earlier one.
    pub fn add<F: Family>(&mut self, kind: Kind<F>) {
        let mut kinds = self
            .families
            .get(&TypeId::of::<F>())
            .and_then(|k| k.downcast_ref::<Kinds<F>>())
            .map_or_else(Kinds::<F>::default, Kinds::clone);
        kinds.list.retain(|k| k.name != kind.name);
        kinds.list.push(kind);
        kinds.names = interned(kinds.list.iter().map(|k| k.name).collect());
        self.families.insert(TypeId::of::<F>(), Arc::new(kinds));
    }

    /// The kinds of family `F` (empty if none is registered).
    pub fn kinds<F: Family>(&self) -> &Kinds<F> {
        static EMPTY: OnceLock<Mutex<HashMap<TypeId, &'static (dyn Any + Send + Sync)>>> =
            OnceLock::new();
        match self.families.get(&TypeId::of::<F>()) {
            Some(k) => k
                .downcast_ref()
                .expect("the family's entry holds its kinds"),
            None => {
                let mut empty = EMPTY
                    .get_or_init(Default::default)
                    .lock()
                    .unwrap_or_else(|e| e.into_inner());
                let entry = *empty
                    .entry(TypeId::of::<F>())
                    .or_insert_with(|| Box::leak(Box::new(Kinds::<F>::default())));
                entry.downcast_ref().expect("an empty family's kinds")
            }
        }
    }
}

/// A `'static` copy of a name list, shared by every registry with the same list (registries are
/// few and long-lived; this keeps each distinct list once).
fn interned(names: Vec<&'static str>) -> &'static [&'static str] {
    static LISTS: OnceLock<Mutex<Vec<&'static [&'static str]>>> = OnceLock::new();
    let mut lists = LISTS
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    if let Some(l) = lists.iter().find(|l| **l == names.as_slice()) {
        return l;
    }
    let leaked: &'static [&'static str] = Box::leak(names.into_boxed_slice());
    lists.push(leaked);
    leaked
}

/// A value of family `F` as a scene holds it: the kind's name and its decoded spec.
pub struct Tagged<F: Family> {
    kind: &'static str,
    spec: Box<F::Spec>,
}

impl<F: Family> Tagged<F> {
    /// A tagged value of kind `kind`.
    pub fn new(kind: &'static str, spec: Box<F::Spec>) -> Self {
        Tagged { kind, spec }
    }

    /// The kind's name, as the scene writes it.
    pub fn kind(&self) -> &'static str {
        self.kind
    }

    /// The decoded spec.
    pub fn spec(&self) -> &F::Spec {
        &self.spec
    }
}

impl<F: Family> Clone for Tagged<F> {
    fn clone(&self) -> Self {
        Tagged {
            kind: self.kind,
            spec: F::clone_spec(&self.spec),
        }
    }
}

impl<F: Family> fmt::Debug for Tagged<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}(", self.kind)?;
        fmt::Debug::fmt(&*self.spec, f)?;
        write!(f, ")")
    }
}

impl<F: Family> PartialEq for Tagged<F> {
    /// Two values are equal when they are of one kind and write the same JSON.
    fn eq(&self, other: &Self) -> bool {
        self.kind == other.kind
            && serde_json::to_value(self).ok() == serde_json::to_value(other).ok()
    }
}

impl<F: Family> Serialize for Tagged<F> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        struct Body<'a, F: Family>(&'a F::Spec);
        impl<F: Family> Serialize for Body<'_, F> {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                erased_serde::serialize(F::serialize(self.0), s)
            }
        }
        s.serialize_newtype_variant(F::ENUM, 0, self.kind, &Body::<F>(&self.spec))
    }
}

impl<F: Family> JsonSchema for Tagged<F> {
    fn schema_name() -> Cow<'static, str> {
        F::ENUM.into()
    }

    fn schema_id() -> Cow<'static, str> {
        format!("{}::Tagged<{}>", module_path!(), std::any::type_name::<F>()).into()
    }

    /// One of the kinds of the registry in scope ([`with_kinds`]), each written as serde writes
    /// an externally tagged enum: an object with the kind's name as its one key and the body as
    /// its value, `{"Engine": {...}}` (RON's `Engine(...)`).
    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        let Some(registry) = registry_in_scope() else {
            return schemars::json_schema!({
                "description": format!(
                    "A {}: no kinds were in scope when this schema was made (a scene's schema is \
                     made for an `App`, which knows the registered kinds)",
                    F::WHAT
                ),
                "not": {},
            });
        };
        let kinds = registry.kinds::<F>();
        let variants: Vec<serde_json::Value> = kinds
            .iter()
            .map(|kind| {
                let body = kind.body_schema(generator);
                serde_json::json!({
                    "title": kind.name(),
                    "type": "object",
                    "properties": { kind.name(): body },
                    "required": [kind.name()],
                    "additionalProperties": false,
                })
            })
            .collect();
        if variants.is_empty() {
            return schemars::json_schema!({
                "description": format!("A {}: none is registered in this composition", F::WHAT),
                "not": {},
            });
        }
        let names: Vec<String> = kinds.names().iter().map(|n| format!("`{n}`")).collect();
        schemars::json_schema!({
            "description": format!(
                "A {}, written `Kind(...)` in RON and `{{\"Kind\": {{...}}}}` in JSON; the kinds \
                 registered in this composition: {}.",
                F::WHAT,
                names.join(", ")
            ),
            "oneOf": variants,
        })
    }
}

/// What a parse keeps in scope: the registry, the source text being parsed (to place a body's
/// errors in it) and the first error of a body, kept with its place.
///
/// A scene is read in one pass, each kind's body straight from the scene's deserializer. Only
/// when that pass fails is the text read again with `source` set: each body is then taken raw and
/// read on its own, so that an error in it keeps ron's error code (did-you-mean, what was found)
/// and is placed in the whole file; the erased pass would have kept only its message.
struct Scope {
    registry: Arc<KindRegistry>,
    /// Start address and length of the text being parsed, when bodies are read from their raw
    /// text (the pass that places an error).
    source: Option<(usize, usize)>,
    body_error: Option<BodyError>,
}

/// An error inside a kind's body, at its byte offset in the whole source.
#[derive(Debug, Clone)]
pub struct BodyError {
    /// Byte offset of the error in the source being parsed.
    pub offset: usize,
    /// ron's error.
    pub code: ron::Error,
}

thread_local! {
    static SCOPE: RefCell<Vec<Scope>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` with `registry` in scope for every [`Tagged`] value it deserializes (nested scopes
/// stack; the innermost wins).
pub fn with_kinds<R>(registry: &Arc<KindRegistry>, f: impl FnOnce() -> R) -> R {
    scoped(registry, None, f).0
}

/// [`with_kinds`] for a second parse of `source` after a first one failed: each kind's body is
/// read from its raw text; returns `f`'s result and the first error inside a kind's body, placed
/// in `source`.
pub(crate) fn with_kinds_parsing<R>(
    registry: &Arc<KindRegistry>,
    source: &str,
    f: impl FnOnce() -> R,
) -> (R, Option<BodyError>) {
    scoped(registry, Some((source.as_ptr() as usize, source.len())), f)
}

fn scoped<R>(
    registry: &Arc<KindRegistry>,
    source: Option<(usize, usize)>,
    f: impl FnOnce() -> R,
) -> (R, Option<BodyError>) {
    SCOPE.with_borrow_mut(|s| {
        s.push(Scope {
            registry: registry.clone(),
            source,
            body_error: None,
        })
    });
    // Popped even if `f` unwinds, so that a caught panic leaves no stale scope behind.
    struct Pop;
    impl Drop for Pop {
        fn drop(&mut self) {
            SCOPE.with_borrow_mut(|s| {
                s.pop();
            });
        }
    }
    let pop = Pop;
    let r = f();
    let body_error = SCOPE.with_borrow_mut(|s| s.last_mut().and_then(|s| s.body_error.take()));
    drop(pop);
    (r, body_error)
}

fn registry_in_scope() -> Option<Arc<KindRegistry>> {
    SCOPE.with_borrow(|s| s.last().map(|s| s.registry.clone()))
}

/// True while bodies are read from their raw text (the pass that places an error).
fn reading_raw() -> bool {
    SCOPE.with_borrow(|s| s.last().is_some_and(|s| s.source.is_some()))
}

/// Where `text` starts in the source being parsed, if it is a slice of it.
fn offset_in_source(text: &str) -> Option<usize> {
    let (start, len) = SCOPE.with_borrow(|s| s.last().and_then(|s| s.source))?;
    let p = text.as_ptr() as usize;
    (p >= start && p + text.len() <= start + len).then(|| p - start)
}

fn keep_body_error(e: BodyError) {
    SCOPE.with_borrow_mut(|s| {
        if let Some(scope) = s.last_mut()
            && scope.body_error.is_none()
        {
            scope.body_error = Some(e);
        }
    });
}

/// The message of the error that stands in for a body's error while ron unwinds the parse (the
/// kept [`BodyError`] replaces it).
pub(crate) const BODY_ERROR: &str = "(error inside a kind's body)";

/// A body's error with the wrapper's name (`K`) replaced by the kind's, as ron names the struct or
/// variant an error is in.
fn named_for_kind(code: ron::Error, kind: &str) -> ron::Error {
    use ron::Error as E;
    let rename = |outer: Option<String>| match outer.as_deref() {
        Some("K") => Some(kind.to_string()),
        _ => outer,
    };
    match code {
        E::NoSuchEnumVariant {
            expected,
            found,
            outer,
        } => E::NoSuchEnumVariant {
            expected,
            found,
            outer: rename(outer),
        },
        E::NoSuchStructField {
            expected,
            found,
            outer,
        } => E::NoSuchStructField {
            expected,
            found,
            outer: rename(outer),
        },
        E::MissingStructField { field, outer } => E::MissingStructField {
            field,
            outer: rename(outer),
        },
        E::DuplicateStructField { field, outer } => E::DuplicateStructField {
            field,
            outer: rename(outer),
        },
        other => other,
    }
}

/// Byte offset in `text` of the 1-based `line` and `col` (in characters) of a ron span.
fn byte_offset(text: &str, line: usize, col: usize) -> usize {
    let mut offset = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return offset
                + l.char_indices()
                    .nth(col.saturating_sub(1))
                    .map_or(l.len(), |(b, _)| b);
        }
        offset += l.len();
    }
    text.len()
}

impl<'de, F: Family> Deserialize<'de> for Tagged<F> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let Some(registry) = registry_in_scope() else {
            return Err(de::Error::custom(format!(
                "cannot read a {}: no kinds are registered in this parse (scenes are read \
                 through an `App`, which knows the registered kinds)",
                F::WHAT
            )));
        };
        d.deserialize_enum(
            F::ENUM,
            &[],
            TaggedVisitor::<F> {
                registry,
                family: std::marker::PhantomData,
            },
        )
    }
}

struct TaggedVisitor<F: Family> {
    registry: Arc<KindRegistry>,
    family: std::marker::PhantomData<F>,
}

impl<'de, F: Family> de::Visitor<'de> for TaggedVisitor<F> {
    type Value = Tagged<F>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a {}", F::WHAT)
    }

    fn visit_enum<A: EnumAccess<'de>>(self, data: A) -> Result<Tagged<F>, A::Error> {
        let (name, body) = data.variant_seed(Identifier)?;
        let kinds = self.registry.kinds::<F>();
        let Some(kind) = kinds.get(&name) else {
            return Err(de::Error::unknown_variant(&name, kinds.names()));
        };
        let kind = kind.clone();
        let spec = body.newtype_variant_seed(BodySeed::<F> { kind: kind.clone() })?;
        Ok(Tagged {
            kind: kind.name,
            spec,
        })
    }
}

/// A kind's name, as an identifier.
struct Identifier;

impl<'de> DeserializeSeed<'de> for Identifier {
    type Value = String;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<String, D::Error> {
        struct V;
        impl de::Visitor<'_> for V {
            type Value = String;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a kind's name")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<String, E> {
                Ok(s.to_string())
            }
        }
        d.deserialize_identifier(V)
    }
}

/// The newtype name under which ron 0.12 gives a value's raw text (`ron::value::RawValue`'s; the
/// tests below fail if a ron upgrade changes it).
const RON_RAW_VALUE: &str = "$ron::private::RawValue";

/// A kind's body: from RON, its raw text decoded by the kind; from any other format (JSON), its
/// value decoded by the kind.
struct BodySeed<F: Family> {
    kind: Kind<F>,
}

impl<'de, F: Family> DeserializeSeed<'de> for BodySeed<F> {
    type Value = Box<F::Spec>;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Box<F::Spec>, D::Error> {
        if !reading_raw() {
            let mut erased = <dyn erased_serde::Deserializer>::erase(d);
            return (self.kind.from_erased)(&mut erased).map_err(de::Error::custom);
        }
        // ron hands a newtype of this name over as its raw text (the name is what
        // `ron::value::RawValue` deserializes through); other formats see a plain newtype.
        d.deserialize_newtype_struct(RON_RAW_VALUE, BodyVisitor(self.kind))
    }
}

struct BodyVisitor<F: Family>(Kind<F>);

impl<'de, F: Family> de::Visitor<'de> for BodyVisitor<F> {
    type Value = Box<F::Spec>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "the body of {} `{}`", F::WHAT, self.0.name)
    }

    fn visit_borrowed_str<E: de::Error>(self, body: &'de str) -> Result<Self::Value, E> {
        self.read_text(body, offset_in_source(body))
    }

    fn visit_str<E: de::Error>(self, body: &str) -> Result<Self::Value, E> {
        self.read_text(body, None)
    }

    fn visit_newtype_struct<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        let value = serde_json::Value::deserialize(d)?;
        (self.0.from_json)(value).map_err(|e| de::Error::custom(format!("in {}: {e}", self.0.name)))
    }
}

impl<F: Family> BodyVisitor<F> {
    fn read_text<E: de::Error>(self, body: &str, at: Option<usize>) -> Result<Box<F::Spec>, E> {
        (self.0.from_ron)(body).map_err(|e| {
            let Some(start) = at else {
                return de::Error::custom(format!("in {}: {e}", self.0.name));
            };
            // From the wrapped text back to the body, then to the whole source.
            let wrapped = format!("{WRAP_PREFIX}{body}\n)");
            let inner = byte_offset(&wrapped, e.span.start.line, e.span.start.col)
                .saturating_sub(WRAP_PREFIX.len())
                .min(body.len());
            keep_body_error(BodyError {
                offset: start + inner,
                code: named_for_kind(e.code, self.0.name),
            });
            de::Error::custom(BODY_ERROR)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A family of test kinds: anything with a name.
    struct Things;

    trait Thing: erased_serde::Serialize + fmt::Debug + Send + Sync {
        fn label(&self) -> String;
        fn clone_box(&self) -> Box<dyn Thing>;
    }

    impl Family for Things {
        type Spec = dyn Thing;
        const ENUM: &'static str = "ThingSpec";
        const WHAT: &'static str = "thing";
        fn serialize(spec: &dyn Thing) -> &dyn erased_serde::Serialize {
            spec
        }
        fn clone_spec(spec: &dyn Thing) -> Box<dyn Thing> {
            spec.clone_box()
        }
    }

    #[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
    #[serde(rename = "Wheel", deny_unknown_fields)]
    struct Wheel {
        name: String,
        radius_m: f64,
    }

    impl Thing for Wheel {
        fn label(&self) -> String {
            format!("wheel {} r={}", self.name, self.radius_m)
        }
        fn clone_box(&self) -> Box<dyn Thing> {
            Box::new(self.clone())
        }
    }

    impl IntoSpec<Things> for Wheel {
        fn into_spec(self) -> Box<dyn Thing> {
            Box::new(self)
        }
    }

    #[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
    struct Pair(String, f64);

    impl Thing for Pair {
        fn label(&self) -> String {
            format!("pair {} {}", self.0, self.1)
        }
        fn clone_box(&self) -> Box<dyn Thing> {
            Box::new(self.clone())
        }
    }

    impl IntoSpec<Things> for Pair {
        fn into_spec(self) -> Box<dyn Thing> {
            Box::new(self)
        }
    }

    #[derive(Debug, Clone, Serialize, Deserialize)]
    struct Doc {
        things: Vec<Tagged<Things>>,
    }

    fn registry() -> Arc<KindRegistry> {
        let mut r = KindRegistry::default();
        r.add(Kind::<Things>::of::<Wheel>("Wheel"));
        r.add(Kind::<Things>::of::<Pair>("Pair"));
        Arc::new(r)
    }

    fn parse(text: &str) -> (Result<Doc, ron::error::SpannedError>, Option<BodyError>) {
        let r = registry();
        with_kinds_parsing(&r, text, || {
            super::super::load::ron_options().from_str::<Doc>(text)
        })
    }

    #[test]
    fn bodies_decode_as_newtype_variants_do() {
        let text = "(things: [Wheel(name: \"a\", radius_m: 0.3), Wheel(name: \"b\", radius_m: 0.4), \
                    Pair(\"p\", 2.0), Wheel( // a comment\n name: \"c\", radius_m: 0.5 // to the end\n)])";
        let (doc, err) = parse(text);
        assert!(
            err.is_none(),
            "{err:?} at {:?}",
            err.as_ref().map(|e| &text[e.offset..])
        );
        let labels: Vec<String> = doc
            .unwrap()
            .things
            .iter()
            .map(|t| t.spec().label())
            .collect();
        assert_eq!(
            labels,
            [
                "wheel a r=0.3",
                "wheel b r=0.4",
                "pair p 2",
                "wheel c r=0.5"
            ]
        );
    }

    #[test]
    fn the_one_pass_read_and_the_raw_read_agree() {
        let text = "(things: [Wheel(name: \"a\", radius_m: 0.3), Pair(\"p\", 2.0), \
                    Wheel( // a comment\n name: \"c\", radius_m: 0.5\n)])";
        let r = registry();
        let direct: Doc =
            with_kinds(&r, || super::super::load::ron_options().from_str(text)).expect("one pass");
        let (raw, err) = parse(text);
        assert!(err.is_none());
        assert_eq!(direct.things, raw.unwrap().things);
    }

    #[test]
    fn an_unknown_kind_is_ron_s_unknown_variant_error_at_the_name() {
        let text = "(things: [\n  Whel(name: \"a\", radius_m: 0.3)])";
        let (doc, _) = parse(text);
        let e = doc.unwrap_err();
        match &e.code {
            ron::Error::NoSuchEnumVariant {
                expected, found, ..
            } => {
                assert_eq!(*found, "Whel");
                assert_eq!(*expected, ["Wheel", "Pair"]);
            }
            other => panic!("{other:?}"),
        }
        assert_eq!((e.span.start.line, e.span.start.col), (2, 3));
    }

    #[test]
    fn an_error_inside_a_body_keeps_ron_s_code_at_its_place_in_the_file() {
        let text = "(things: [Pair(\"p\", 1.0),\n  Wheel(name: \"a\",\n    radius: 0.3)])";
        let (doc, err) = parse(text);
        assert!(doc.is_err());
        let err = err.expect("the body's error is kept");
        assert!(
            matches!(&err.code, ron::Error::NoSuchStructField { found, .. } if found == "radius"),
            "{:?}",
            err.code
        );
        assert_eq!(&text[err.offset..err.offset + 6], "radius");
    }

    #[test]
    fn a_parse_without_a_registry_is_an_error_not_a_panic() {
        let e = super::super::load::ron_options()
            .from_str::<Doc>("(things: [Pair(\"p\", 1.0)])")
            .unwrap_err();
        assert!(
            e.code.to_string().contains("no kinds are registered"),
            "{e}"
        );
    }

    #[test]
    fn the_schema_of_a_tagged_value_is_one_of_the_kinds_in_scope() {
        let r = registry();
        let schema = with_kinds(&r, || {
            schemars::SchemaGenerator::default().into_root_schema_for::<Tagged<Things>>()
        })
        .to_value();
        let variants = schema["oneOf"].as_array().unwrap();
        let titles: Vec<&str> = variants
            .iter()
            .map(|v| v["title"].as_str().unwrap())
            .collect();
        assert_eq!(titles, ["Wheel", "Pair"]);
        assert_eq!(variants[0]["required"], serde_json::json!(["Wheel"]));
        assert_eq!(
            variants[0]["properties"]["Wheel"]["$ref"], "#/$defs/Wheel",
            "the body is the spec's own schema"
        );
        assert_eq!(
            schema["$defs"]["Wheel"]["required"],
            serde_json::json!(["name", "radius_m"])
        );
        assert_eq!(schema["$defs"]["Pair"]["type"], "array", "a tuple struct");
    }

    #[test]
    fn values_round_trip_through_ron_and_json() {
        let (doc, _) = parse("(things: [Wheel(name: \"a\", radius_m: 0.3), Pair(\"p\", 2.0)])");
        let doc = doc.unwrap();
        let r = registry();
        let json = serde_json::to_value(&doc).unwrap();
        assert_eq!(json["things"][0]["Wheel"]["radius_m"], 0.3);
        let back: Doc = with_kinds(&r, || serde_json::from_value(json)).unwrap();
        assert_eq!(back.things, doc.things);
        let text = super::super::load::ron_options().to_string(&doc).unwrap();
        let (again, _) = parse(&text);
        assert_eq!(again.unwrap().things, doc.things, "{text}");
    }
}
