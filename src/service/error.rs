//! The service's error type: every refusal as an RFC 9457 `application/problem+json` body
//! with a stable `code`, plus the JSON extractor that turns body rejections into the same.

use super::members::{MembersError, check_members};
use super::sessions::StoreError;
use crate::error::PlanError;
use axum::Json;
use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{FromRequest, FromRequestParts, Path, Request};
use axum::http::request::Parts;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::de::{self, DeserializeOwned, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};
use std::marker::PhantomData;
use utoipa::{IntoResponses, ToSchema};

/// The problem document sent with every error response (RFC 9457).
// `Problem` in the OpenAPI document, as stations and their generated clients know it.
#[derive(Debug, Clone, Serialize, ToSchema)]
#[schema(as = Problem)]
pub struct ProblemDocument {
    /// A URI naming the problem type: `urn:uav-planner:problem:{code}`.
    #[serde(rename = "type")]
    pub problem_type: String,
    /// Short human-readable summary of the problem type.
    pub title: String,
    /// The HTTP status code.
    pub status: u16,
    /// What went wrong with this request.
    pub detail: String,
    /// Stable machine-readable code, e.g. `invalid_input` or `version_conflict`.
    pub code: String,
    /// The offending request field, for `invalid_input`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// For a failed pure-APF run: the trajectory flown, `[x, y]` metres.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Vec<Vec<f64>>>)]
    pub partial_route: Option<Vec<crate::model::geometry::Point>>,
    /// For `no_route` refused by the safety gate at a moving or windowed threat or zone:
    /// which, when and where.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub blocked_by: Option<BlockedBy>,
    /// For `conflict`: the other aircraft the route cannot keep separation from, where and
    /// when (from this aircraft's view).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub conflicts: Option<Vec<super::airspace::Conflict>>,
}

/// The moving threat or zone a refused route met.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct BlockedBy {
    /// Its id.
    pub id: String,
    /// When, seconds of mission time.
    pub time_s: f64,
    /// Where the aircraft would have been, in the request's frame.
    #[schema(value_type = Vec<f64>, min_items = 2, max_items = 2)]
    pub position: crate::model::geometry::Point,
}

/// What a route was refused at.
#[derive(Debug, Clone)]
enum Blocker {
    /// A moving or windowed threat or zone.
    Moving(BlockedBy),
    /// Other aircraft it cannot keep separation from.
    Aircraft(Vec<super::airspace::Conflict>),
}

/// An error on its way to the client.
#[derive(Debug, Clone)]
pub struct ApiError {
    status: StatusCode,
    code: &'static str,
    detail: String,
    field: Option<String>,
    // Boxed slices: the error travels in every handler's `Result`, kept small.
    partial_route: Option<Box<[crate::model::geometry::Point]>>,
    /// What blocked a refused route: rare, so boxed.
    blocker: Option<Box<Blocker>>,
    retry_after_s: Option<u64>,
}

impl ApiError {
    /// An error with a status, a code and a detail.
    #[must_use]
    pub fn new(status: StatusCode, code: &'static str, detail: impl Into<String>) -> Self {
        ApiError {
            status,
            code,
            detail: detail.into(),
            field: None,
            partial_route: None,
            blocker: None,
            retry_after_s: None,
        }
    }

    /// 409 `conflict`: the route cannot keep separation from these aircraft.
    #[must_use]
    pub fn conflict(conflicts: Vec<super::airspace::Conflict>) -> Self {
        let ids: Vec<String> = conflicts
            .iter()
            .map(|c| format!("`{}`", c.uav_id))
            .collect();
        ApiError {
            blocker: Some(Box::new(Blocker::Aircraft(conflicts))),
            ..ApiError::new(
                StatusCode::CONFLICT,
                "conflict",
                format!(
                    "no route keeps separation from aircraft {} of the airspace",
                    ids.join(", ")
                ),
            )
        }
    }

    /// This error with the conflicts it lists (a 409 `conflict`'s) mapped by `f`.
    #[must_use]
    pub fn with_conflicts(
        self,
        f: impl Fn(&super::airspace::Conflict) -> super::airspace::Conflict,
    ) -> Self {
        match self.blocker.as_deref() {
            // The detail names them too.
            Some(Blocker::Aircraft(conflicts)) => {
                ApiError::conflict(conflicts.iter().map(f).collect())
            }
            _ => self,
        }
    }

    /// 422 `invalid_input` naming `field`.
    #[must_use]
    pub fn invalid(field: impl Into<String>, detail: impl Into<String>) -> Self {
        let field = field.into();
        ApiError {
            field: Some(field),
            ..ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, "invalid_input", detail)
        }
    }

    /// 422 `unknown_field`: a member the request's schema does not name, at `field`.
    #[must_use]
    pub fn unknown_field(field: impl Into<String>, detail: impl Into<String>) -> Self {
        ApiError {
            field: Some(field.into()),
            ..ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, "unknown_field", detail)
        }
    }

    /// 400 `invalid_query`: a query string that does not parse or is out of range.
    #[must_use]
    pub fn invalid_query(detail: impl Into<String>) -> Self {
        ApiError::new(StatusCode::BAD_REQUEST, "invalid_query", detail)
    }

    /// 503 `overloaded`, asking the client to retry after a second.
    #[must_use]
    pub fn overloaded() -> Self {
        ApiError {
            retry_after_s: Some(1),
            ..ApiError::new(
                StatusCode::SERVICE_UNAVAILABLE,
                "overloaded",
                "all planners are busy and the queue is full; retry shortly",
            )
        }
    }

    /// 404 `session_not_found`.
    #[must_use]
    pub fn session_not_found(uav_id: &str) -> Self {
        ApiError::new(
            StatusCode::NOT_FOUND,
            "session_not_found",
            format!("no session for aircraft `{uav_id}`"),
        )
    }

    /// The stable code.
    #[must_use]
    pub fn code(&self) -> &'static str {
        self.code
    }
}

impl From<PlanError> for ApiError {
    fn from(e: PlanError) -> Self {
        let detail = e.to_string();
        let code = e.code();
        let status = StatusCode::UNPROCESSABLE_ENTITY;
        if let Some((id, time_s, position)) = e.blocked_by() {
            return ApiError {
                blocker: Some(Box::new(Blocker::Moving(BlockedBy {
                    id: id.to_owned(),
                    time_s,
                    position,
                }))),
                ..ApiError::new(status, code, detail)
            };
        }
        match e {
            PlanError::InvalidInput { field, .. } => ApiError::invalid(field, detail),
            PlanError::Apf { partial_route, .. } => ApiError {
                partial_route: Some(partial_route.into_boxed_slice()),
                ..ApiError::new(status, code, detail)
            },
            _ => ApiError::new(status, code, detail),
        }
    }
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        let detail = e.to_string();
        match e {
            StoreError::VersionConflict { .. } | StoreError::AirspaceChanged { .. } => {
                ApiError::new(StatusCode::CONFLICT, "version_conflict", detail)
            }
            StoreError::NotFound(id) => ApiError::session_not_found(&id),
            StoreError::Full(_) => ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "session_limit_reached",
                detail,
            ),
            StoreError::Unavailable(_) => ApiError {
                retry_after_s: Some(1),
                ..ApiError::new(StatusCode::SERVICE_UNAVAILABLE, "store_unavailable", detail)
            },
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        if self.status.is_server_error() {
            tracing::warn!(code = self.code, detail = %self.detail, "request failed");
        }
        let problem = ProblemDocument {
            problem_type: format!("urn:uav-planner:problem:{}", self.code),
            title: self.status.canonical_reason().unwrap_or("Error").to_owned(),
            status: self.status.as_u16(),
            detail: self.detail,
            code: self.code.to_owned(),
            field: self.field,
            partial_route: self.partial_route.map(Vec::from),
            blocked_by: None,
            conflicts: None,
        };
        let problem = match self.blocker.map(|b| *b) {
            Some(Blocker::Moving(b)) => ProblemDocument {
                blocked_by: Some(b),
                ..problem
            },
            Some(Blocker::Aircraft(c)) => ProblemDocument {
                conflicts: Some(c),
                ..problem
            },
            None => problem,
        };
        let mut response = (self.status, Json(problem)).into_response();
        let headers = response.headers_mut();
        headers.insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/problem+json"),
        );
        if let Some(seconds) = self.retry_after_s {
            headers.insert(header::RETRY_AFTER, HeaderValue::from(seconds));
        }
        response
    }
}

/// The most time a whole request body may take to arrive (a request extension the router
/// sets): a body that trickles in or never ends is 408 `request_timeout`.
#[derive(Debug, Clone, Copy)]
pub struct BodyReadTimeout(pub std::time::Duration);

/// A JSON body whose rejections are problem documents: malformed JSON is 400
/// `malformed_json`, a key given twice in one object 400 `duplicate_key`, a wrong content type
/// 415, an oversized body 413, a member `T`'s schema does not name 422 `unknown_field`, and a
/// body of the wrong shape 422 `invalid_input` naming the field.
pub struct ApiJson<T>(pub T);

impl<T: DeserializeOwned + ToSchema, S: Send + Sync> FromRequest<S> for ApiJson<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, ApiError> {
        let body = BodyOf::<T>::from_request(req, state).await?;
        parse_as(body.0).map(ApiJson)
    }
}

/// A JSON body refused as [`ApiJson`] refuses it, but left as JSON for the handler to read in
/// parts (so that errors name their members): every member it holds is one schema `T` names.
pub struct BodyOf<T>(pub serde_json::Value, pub PhantomData<T>);

impl<T: ToSchema, S: Send + Sync> FromRequest<S> for BodyOf<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, ApiError> {
        if !is_json(req.headers()) {
            return Err(ApiError::new(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported_media_type",
                "the body must be JSON, sent with `Content-Type: application/json`",
            ));
        }
        let deadline = req.extensions().get::<BodyReadTimeout>().map(|t| t.0);
        let read = Bytes::from_request(req, state);
        let read = match deadline {
            Some(limit) => tokio::time::timeout(limit, read).await.map_err(|_| {
                ApiError::new(
                    StatusCode::REQUEST_TIMEOUT,
                    "request_timeout",
                    format!(
                        "the request body did not arrive within {} s",
                        limit.as_secs_f64()
                    ),
                )
            })?,
            None => read.await,
        };
        let body = decode_json(&read.map_err(|rejection| reject_body(&rejection))?)?;
        check_members(&T::name(), &body).map_err(|e| match e {
            MembersError::Unknown { field, detail } => ApiError::unknown_field(field, detail),
            MembersError::NoSchema(_) => {
                ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", e.to_string())
            }
        })?;
        Ok(BodyOf(body, PhantomData))
    }
}

/// `application/json` or any `application/*+json`, as axum's own `Json` accepts.
fn is_json(headers: &HeaderMap) -> bool {
    let Some(value) = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
    else {
        return false;
    };
    let essence = value.split(';').next().unwrap_or_default().trim();
    let essence = essence.to_ascii_lowercase();
    essence
        .strip_prefix("application/")
        .is_some_and(|subtype| subtype == "json" || subtype.ends_with("+json"))
}

/// Decodes a JSON document, refusing an object that repeats a key: RFC 8259 leaves such
/// documents' meaning open, and a route planned from a key the station did not mean is
/// worse than a refusal.
///
/// # Errors
/// 400 `malformed_json` (syntax, nesting deeper than 128, numbers out of range, trailing
/// bytes) or 400 `duplicate_key` naming the key's path.
pub fn decode_json(body: &[u8]) -> Result<serde_json::Value, ApiError> {
    let mut deserializer = serde_json::Deserializer::from_slice(body);
    let UniqueKeys(value) = serde_path_to_error::deserialize(&mut deserializer)
        .map_err(|e| undecodable(&e.path().to_string(), &e.into_inner()))?;
    deserializer.end().map_err(|e| undecodable(".", &e))?;
    Ok(value)
}

fn undecodable(path: &str, error: &serde_json::Error) -> ApiError {
    if error.classify() != serde_json::error::Category::Data {
        return ApiError::new(
            StatusCode::BAD_REQUEST,
            "malformed_json",
            format!("the body is not valid JSON: {error}"),
        );
    }
    // The only data error `UniqueKeys` raises is a repeated key, named between backticks.
    let message = error.to_string();
    let key = match (message.find('`'), message.rfind('`')) {
        (Some(open), Some(close)) if open < close => &message[open + 1..close],
        _ => "",
    };
    let field = if path == "." {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    };
    ApiError {
        field: Some(field.clone()),
        ..ApiError::new(
            StatusCode::BAD_REQUEST,
            "duplicate_key",
            format!("the body gives `{field}` more than once"),
        )
    }
}

/// A JSON value read with every object's keys checked for repeats.
struct UniqueKeys(serde_json::Value);

impl<'de> Deserialize<'de> for UniqueKeys {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer
            .deserialize_any(UniqueKeysVisitor)
            .map(UniqueKeys)
    }
}

struct UniqueKeysVisitor;

impl<'de> Visitor<'de> for UniqueKeysVisitor {
    type Value = serde_json::Value;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, v: bool) -> Result<Self::Value, E> {
        Ok(v.into())
    }

    fn visit_i64<E>(self, v: i64) -> Result<Self::Value, E> {
        Ok(v.into())
    }

    fn visit_u64<E>(self, v: u64) -> Result<Self::Value, E> {
        Ok(v.into())
    }

    fn visit_f64<E>(self, v: f64) -> Result<Self::Value, E> {
        // serde_json refuses non-finite literals, so every f64 here is a JSON number.
        Ok(v.into())
    }

    fn visit_str<E>(self, v: &str) -> Result<Self::Value, E> {
        Ok(v.into())
    }

    fn visit_string<E>(self, v: String) -> Result<Self::Value, E> {
        Ok(v.into())
    }

    fn visit_unit<E>(self) -> Result<Self::Value, E> {
        Ok(serde_json::Value::Null)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut items = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(4096));
        while let Some(UniqueKeys(item)) = seq.next_element()? {
            items.push(item);
        }
        Ok(serde_json::Value::Array(items))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut object = serde_json::Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if object.contains_key(&key) {
                return Err(de::Error::custom(format_args!("duplicate key `{key}`")));
            }
            let UniqueKeys(value) = map.next_value()?;
            object.insert(key, value);
        }
        Ok(serde_json::Value::Object(object))
    }
}

/// Reads `value` as a `T`; a mismatch is 422 `invalid_input` naming the field's path.
///
/// # Errors
/// That 422.
pub fn parse_as<T: DeserializeOwned>(value: serde_json::Value) -> Result<T, ApiError> {
    read_under(value, None)
}

/// Reads `value` as a `T`, naming a mismatch by its path below `member` (the whole body
/// when `None`).
fn read_under<T: DeserializeOwned>(
    value: serde_json::Value,
    member: Option<&str>,
) -> Result<T, ApiError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let field = match (member, path.as_str()) {
            (None, ".") => "body".to_owned(),
            (None, p) => p.to_owned(),
            (Some(key), ".") => key.to_owned(),
            (Some(key), p) if p.starts_with('[') => format!("{key}{p}"),
            (Some(key), p) => format!("{key}.{p}"),
        };
        ApiError::invalid(
            field.clone(),
            format!("invalid {field}: {}", e.into_inner()),
        )
    })
}

/// Splits member `key` off a JSON object and reads both parts: for bodies that add a member to
/// a core type, which `#[serde(flatten)]` would read without field paths in its errors.
///
/// # Errors
/// 422 `invalid_input` naming the field.
pub fn split_member<K: DeserializeOwned + Default, T: DeserializeOwned>(
    mut value: serde_json::Value,
    key: &str,
) -> Result<(K, T), ApiError> {
    let part = match value.as_object_mut().and_then(|o| o.remove(key)) {
        Some(member) => read_under(member, Some(key))?,
        None => K::default(),
    };
    Ok((part, parse_as(value)?))
}

/// Splits members `keys` off a JSON object, reading them as one `K` (errors name the member).
///
/// # Errors
/// 422 `invalid_input` naming the field.
pub fn split_members<K: DeserializeOwned>(
    mut value: serde_json::Value,
    keys: &[&str],
) -> Result<(K, serde_json::Value), ApiError> {
    let mut part = serde_json::Map::new();
    if let Some(object) = value.as_object_mut() {
        for key in keys {
            if let Some(member) = object.remove(*key) {
                part.insert((*key).to_owned(), member);
            }
        }
    }
    Ok((read_under(serde_json::Value::Object(part), None)?, value))
}

fn reject_body(rejection: &BytesRejection) -> ApiError {
    if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
        ApiError::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            "payload_too_large",
            "the request body is larger than the server accepts",
        )
    } else {
        ApiError::new(
            StatusCode::BAD_REQUEST,
            "malformed_json",
            format!("the body could not be read: {}", rejection.body_text()),
        )
    }
}

/// Refuses an identifier that cannot be a path segment as it is (aircraft ids, airspace
/// names): 1–128 letters, digits, `-`, `_`, `.` or `:`.
///
/// # Errors
/// 422 `invalid_input` naming `field`.
pub fn check_identifier(field: &str, value: &str) -> Result<(), ApiError> {
    let fine = !value.is_empty()
        && value.len() <= 128
        && value
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.:".contains(c));
    if fine {
        Ok(())
    } else {
        Err(ApiError::invalid(
            field,
            "must be 1-128 characters of letters, digits, '-', '_', '.' or ':'",
        ))
    }
}

/// The `{uav_id}` of a session's route. A path segment that does not decode (invalid
/// percent-encoding or UTF-8) is 400 `invalid_path` as a problem document, not axum's
/// plain-text refusal.
pub struct UavId(pub String);

impl<S: Send + Sync> FromRequestParts<S> for UavId {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, ApiError> {
        Path::<String>::from_request_parts(parts, state)
            .await
            .map(|Path(id)| UavId(id))
            .map_err(|rejection| {
                ApiError::new(
                    StatusCode::BAD_REQUEST,
                    "invalid_path",
                    format!("the aircraft id in the path: {}", rejection.body_text()),
                )
            })
    }
}

/// The rejections of an operation on one aircraft's session.
#[derive(IntoResponses)]
pub enum SessionRejections {
    /// The aircraft id in the path does not decode.
    #[response(
        status = 400,
        description = "The aircraft id in the path is not valid percent-encoded UTF-8 (`invalid_path`)",
        content_type = "application/problem+json"
    )]
    InvalidPath(ProblemDocument),
    /// A tokens file is configured and the request has no valid bearer token.
    #[response(
        status = 401,
        description = "A tokens file is configured and no valid token was sent (`unauthorized`)",
        content_type = "application/problem+json"
    )]
    Unauthorized(ProblemDocument),
    /// No session for the aircraft, or one another token owns.
    #[response(
        status = 404,
        description = "No such session, or another token's (`session_not_found`)",
        content_type = "application/problem+json"
    )]
    NotFound(ProblemDocument),
}

/// The rejections every JSON-body operation may answer with.
#[derive(IntoResponses)]
pub enum BodyRejections {
    /// The body is not valid JSON.
    #[response(
        status = 400,
        description = "Malformed JSON (`malformed_json`) or a key given twice in one object (`duplicate_key`)",
        content_type = "application/problem+json"
    )]
    Malformed(ProblemDocument),
    /// A tokens file is configured and the request has no valid bearer token.
    #[response(
        status = 401,
        description = "No valid bearer token (`unauthorized`), when a tokens file is configured",
        content_type = "application/problem+json"
    )]
    Unauthorized(ProblemDocument),
    /// The body did not arrive in time.
    #[response(
        status = 408,
        description = "The body did not arrive within the body-read timeout (`request_timeout`)",
        content_type = "application/problem+json"
    )]
    TimedOut(ProblemDocument),
    /// The body is larger than the limit.
    #[response(
        status = 413,
        description = "Body too large (`payload_too_large`)",
        content_type = "application/problem+json"
    )]
    TooLarge(ProblemDocument),
    /// The body is not JSON.
    #[response(
        status = 415,
        description = "Not JSON (`unsupported_media_type`)",
        content_type = "application/problem+json"
    )]
    NotJson(ProblemDocument),
    /// The body is JSON of the wrong shape, or its values are refused.
    #[response(
        status = 422,
        description = "Invalid input or no route (`invalid_input`, `unknown_field` (a member the schema does not name, at any depth, in `field`), `out_of_bounds`, `out_of_operating_area`, `start_in_zone`, `goal_in_zone`, `start_in_threat`, `goal_in_threat`, `no_route`, `search_budget_exceeded`, `local_minimum`, `goal_unreachable`, …)",
        content_type = "application/problem+json"
    )]
    Invalid(ProblemDocument),
    /// Every planner is busy and the queue is full.
    #[response(
        status = 503,
        description = "Overloaded (`overloaded`); retry after the `Retry-After` seconds",
        content_type = "application/problem+json"
    )]
    Overloaded(ProblemDocument),
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn json_value() -> impl Strategy<Value = serde_json::Value> {
        let leaf = prop_oneof![
            Just(serde_json::Value::Null),
            any::<bool>().prop_map(serde_json::Value::from),
            any::<i64>().prop_map(serde_json::Value::from),
            any::<u64>().prop_map(serde_json::Value::from),
            (-1e300..1e300f64).prop_map(serde_json::Value::from),
            ".*".prop_map(serde_json::Value::from),
        ];
        leaf.prop_recursive(4, 64, 8, |inner| {
            prop_oneof![
                prop::collection::vec(inner.clone(), 0..8).prop_map(serde_json::Value::Array),
                prop::collection::btree_map(".*", inner, 0..8)
                    .prop_map(|m| serde_json::Value::Object(m.into_iter().collect())),
            ]
        })
    }

    proptest! {
        /// Without repeated keys, a document decodes to the value it was written from (floats
        /// exactly: serde_json's `float_roundtrip` is on).
        #[test]
        fn documents_without_repeats_decode_as_serde_json_reads_them(value in json_value()) {
            let text = serde_json::to_vec(&value).unwrap();
            prop_assert_eq!(decode_json(&text).unwrap(), value);
        }
    }

    #[test]
    fn a_repeated_key_is_named_by_its_path() {
        let refusal = decode_json(br#"{"a": [{"b": 1}, {"b`c": 1, "b`c": 2}]}"#).unwrap_err();
        assert_eq!(refusal.code(), "duplicate_key");
        assert_eq!(refusal.field.as_deref(), Some("a[1].b`c"));
        let trailing = decode_json(br#"{"a": 1} x"#).unwrap_err();
        assert_eq!(trailing.code(), "malformed_json");
    }
}
