//! Request members the service does not know, refused at any depth: the generated OpenAPI
//! document is closed over what each request body may hold ([`close_request_bodies`]) and a
//! body is walked against that same document before it is read ([`check_members`]), so the
//! schema published and the members accepted cannot differ.

use serde_json::{Map, Value};
use std::collections::BTreeSet;
use std::sync::LazyLock;

/// Schemas of formats defined elsewhere, whose writers add members of their own: a
/// QGroundControl `geoFence` (each of its parts carries a `version`) and a GeoJSON geometry
/// (RFC 7946 allows `bbox` and foreign members). They stay open.
const OPEN_FORMATS: [&str; 5] = [
    "GeoFence",
    "FenceCircle",
    "FenceCircleShape",
    "FencePolygon",
    "GeoJsonPolygon",
];

/// The most unknown members one refusal lists (the first is its `field`).
const MAX_LISTED: usize = 8;

/// The components' schemas of the service's document, as published.
static SCHEMAS: LazyLock<Map<String, Value>> = LazyLock::new(|| {
    match super::openapi()
        .pointer_mut("/components/schemas")
        .map(Value::take)
    {
        Some(Value::Object(schemas)) => schemas,
        _ => Map::new(),
    }
});

/// Closes the schemas a request body reaches (`additionalProperties: false`), formats of
/// their own (`OPEN_FORMATS`) excepted; a schema made of others (`allOf`, from flattened
/// members) first becomes one object holding all their members, since JSON Schema closes each
/// part of an `allOf` on its own members and no body could then satisfy them all.
pub fn close_request_bodies(doc: &mut Value) {
    let bodies: Vec<String> = doc
        .get("paths")
        .and_then(Value::as_object)
        .into_iter()
        .flat_map(Map::values)
        .filter_map(Value::as_object)
        .flat_map(Map::values)
        .filter_map(|op| op.pointer("/requestBody/content/application~1json/schema/$ref"))
        .filter_map(Value::as_str)
        .filter_map(schema_name)
        .map(str::to_owned)
        .collect();
    let Some(Value::Object(schemas)) = doc.pointer_mut("/components/schemas") else {
        return;
    };
    let mut reached = BTreeSet::new();
    let mut pending = bodies;
    while let Some(name) = pending.pop() {
        if OPEN_FORMATS.contains(&name.as_str()) || !reached.insert(name.clone()) {
            continue;
        }
        if let Some(schema) = schemas.get(&name) {
            collect_refs(schema, &mut pending);
        }
    }
    for name in &reached {
        if let Some(merged) = schemas.get(name).and_then(|s| merged_all_of(schemas, s, 0)) {
            schemas.insert(name.clone(), merged);
        }
    }
    for name in &reached {
        if let Some(schema) = schemas.get_mut(name) {
            close_objects(schema);
        }
    }
}

/// `Name` of a `#/components/schemas/Name` reference.
fn schema_name(reference: &str) -> Option<&str> {
    reference.strip_prefix("#/components/schemas/")
}

/// Pushes the name of every schema `schema` refers to.
fn collect_refs(schema: &Value, names: &mut Vec<String>) {
    match schema {
        Value::Object(object) => {
            if let Some(name) = object
                .get("$ref")
                .and_then(Value::as_str)
                .and_then(schema_name)
            {
                names.push(name.to_owned());
            }
            object.values().for_each(|v| collect_refs(v, names));
        }
        Value::Array(items) => items.iter().for_each(|v| collect_refs(v, names)),
        _ => {}
    }
}

/// Deepest chain of `allOf` references followed (a cycle would be a bug in the types).
const MAX_MERGE_DEPTH: usize = 8;

/// `schema`'s `allOf` as one object of all its parts' members, or `None` when it has none or
/// a part is not an object of named members.
fn merged_all_of(schemas: &Map<String, Value>, schema: &Value, depth: usize) -> Option<Value> {
    let parts = schema.get("allOf")?.as_array()?;
    if depth > MAX_MERGE_DEPTH {
        return None;
    }
    let (mut properties, mut required) = (Map::new(), BTreeSet::new());
    for part in parts {
        let resolved = match part
            .get("$ref")
            .and_then(Value::as_str)
            .and_then(schema_name)
        {
            Some(name) => schemas.get(name)?,
            None => part,
        };
        let owned;
        let object = if resolved.get("allOf").is_some() {
            owned = merged_all_of(schemas, resolved, depth + 1)?;
            &owned
        } else {
            resolved
        };
        properties.extend(object.get("properties")?.as_object()?.clone());
        if let Some(names) = object.get("required").and_then(Value::as_array) {
            required.extend(names.iter().filter_map(Value::as_str).map(str::to_owned));
        }
    }
    let mut merged = Map::new();
    merged.insert("type".into(), "object".into());
    if let Some(description) = schema.get("description") {
        merged.insert("description".into(), description.clone());
    }
    if !required.is_empty() {
        merged.insert("required".into(), required.into_iter().collect());
    }
    merged.insert("properties".into(), properties.into());
    Some(merged.into())
}

/// Marks every object of named members in `schema` (nested ones included, referenced ones
/// not: they are closed by name) as holding no others.
fn close_objects(schema: &mut Value) {
    match schema {
        Value::Object(object) => {
            if object.contains_key("properties") && !object.contains_key("additionalProperties") {
                object.insert("additionalProperties".into(), false.into());
            }
            if let Some(Value::Object(properties)) = object.get_mut("properties") {
                properties.values_mut().for_each(close_objects);
            }
            for key in ["items", "additionalProperties"] {
                if let Some(inner) = object.get_mut(key) {
                    close_objects(inner);
                }
            }
            for key in ["oneOf", "anyOf", "allOf", "prefixItems"] {
                if let Some(Value::Array(parts)) = object.get_mut(key) {
                    parts.iter_mut().for_each(close_objects);
                }
            }
        }
        Value::Array(items) => items.iter_mut().for_each(close_objects),
        _ => {}
    }
}

/// Why a body's members were refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MembersError {
    /// Members the schema does not name: the first (as `vehicle.safety_margn_m` or
    /// `threats[2].radius`) and a message listing them.
    #[error("{detail}")]
    Unknown {
        /// The first, where it is.
        field: String,
        /// What is wrong, with the others and a likely meant name.
        detail: String,
    },
    /// The document has no schema of that name (a body type not registered with the routes).
    #[error("no schema `{0}` to check the body against")]
    NoSchema(String),
}

/// Refuses `body` when it holds a member the schema `schema` (a component of the published
/// document) does not name, at any depth.
///
/// # Errors
/// [`MembersError`].
pub fn check_members(schema: &str, body: &Value) -> Result<(), MembersError> {
    let walker = Walker { schemas: &SCHEMAS };
    let root = SCHEMAS
        .get(schema)
        .ok_or_else(|| MembersError::NoSchema(schema.to_owned()))?;
    let mut unknown = Vec::new();
    walker.unknown(root, body, At::Body, &mut unknown);
    let Some(first) = unknown.first() else {
        return Ok(());
    };
    let suggestion = first
        .suggestion
        .as_ref()
        .map(|close| format!(" (did you mean `{close}`?)"))
        .unwrap_or_default();
    let others: Vec<&str> = unknown[1..].iter().map(|u| u.path.as_str()).collect();
    let also = if others.is_empty() {
        String::new()
    } else {
        format!("; also unknown: {}", others.join(", "))
    };
    let detail = format!("unknown member `{}`{suggestion}{also}", first.path);
    Err(MembersError::Unknown {
        field: first.path.clone(),
        detail,
    })
}

/// Where a value is in the body, rendered only for a member refused (most bodies have none,
/// and a 2000-threat body has tens of thousands of values).
#[derive(Clone, Copy)]
enum At<'p> {
    Body,
    Member(&'p At<'p>, &'p str),
    Item(&'p At<'p>, usize),
}

impl std::fmt::Display for At<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            At::Body => Ok(()),
            At::Member(At::Body, key) => f.write_str(key),
            At::Member(parent, key) => write!(f, "{parent}.{key}"),
            At::Item(parent, k) => write!(f, "{parent}[{k}]"),
        }
    }
}

/// A member no schema names.
struct Unknown {
    /// Where, as `vehicle.safety_margn_m`.
    path: String,
    /// The known member of the same object it is most like, when one is close.
    suggestion: Option<String>,
}

/// Least likeness (Jaro–Winkler) at which a known member is offered for an unknown one.
const SUGGESTION_LIKENESS: f64 = 0.8;

struct Walker<'a> {
    schemas: &'a Map<String, Value>,
}

impl<'a> Walker<'a> {
    /// `schema` with its reference followed.
    fn resolved(&self, schema: &'a Value) -> &'a Value {
        match schema
            .get("$ref")
            .and_then(Value::as_str)
            .and_then(schema_name)
        {
            Some(name) => self.schemas.get(name).unwrap_or(schema),
            None => schema,
        }
    }

    /// Whether `schema` may describe `value` (a schema naming no type may).
    fn admits(schema: &Value, value: &Value) -> bool {
        let kind = match value {
            Value::Object(_) => "object",
            Value::Array(_) => "array",
            _ => return true,
        };
        match schema.get("type") {
            Some(Value::String(t)) => t == kind,
            Some(Value::Array(types)) => types.iter().any(|t| t == kind),
            _ => true,
        }
    }

    /// Appends the members of `value` that `schema` does not name (at most [`MAX_LISTED`]).
    fn unknown(&self, schema: &'a Value, value: &Value, path: At, out: &mut Vec<Unknown>) {
        if out.len() >= MAX_LISTED {
            return;
        }
        let schema = self.resolved(schema);
        if !matches!(value, Value::Object(_) | Value::Array(_)) {
            return;
        }
        if let Some(alternatives) = schema
            .get("oneOf")
            .or_else(|| schema.get("anyOf"))
            .and_then(Value::as_array)
        {
            // The alternative the value fits best: the fewest unknown members.
            let best = alternatives
                .iter()
                .map(|alternative| self.resolved(alternative))
                .filter(|alternative| Self::admits(alternative, value))
                .map(|alternative| {
                    let mut found = Vec::new();
                    self.unknown(alternative, value, path, &mut found);
                    found
                })
                .min_by_key(Vec::len);
            out.extend(best.unwrap_or_default());
            out.truncate(MAX_LISTED);
            return;
        }
        match value {
            Value::Object(members) => self.unknown_members(schema, members, path, out),
            Value::Array(items) => {
                if let Some(item_schema) = schema.get("items") {
                    for (k, item) in items.iter().enumerate() {
                        self.unknown(item_schema, item, At::Item(&path, k), out);
                    }
                }
            }
            _ => {}
        }
    }

    fn unknown_members(
        &self,
        schema: &'a Value,
        members: &Map<String, Value>,
        path: At,
        out: &mut Vec<Unknown>,
    ) {
        let properties = schema.get("properties").and_then(Value::as_object);
        let additional = schema.get("additionalProperties");
        for (key, member) in members {
            let at = At::Member(&path, key);
            match (properties.and_then(|p| p.get(key)), additional) {
                (Some(member_schema), _) => self.unknown(member_schema, member, at, out),
                (None, Some(Value::Bool(false))) => out.push(Unknown {
                    suggestion: properties.and_then(|p| most_like(key, p)),
                    path: at.to_string(),
                }),
                (None, Some(extra @ Value::Object(_))) => self.unknown(extra, member, at, out),
                (None, _) => {}
            }
            if out.len() >= MAX_LISTED {
                return;
            }
        }
    }
}

/// The name in `known` most like `key`, when it is like enough to be what was meant.
fn most_like(key: &str, known: &Map<String, Value>) -> Option<String> {
    known
        .keys()
        .map(|name| (strsim::jaro_winkler(key, name), name))
        .filter(|(likeness, _)| *likeness >= SUGGESTION_LIKENESS)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, name)| name.clone())
}
