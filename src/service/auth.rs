//! Optional bearer-token authentication: with a tokens file, every `/v1` route (and, if asked,
//! `/metrics`) needs `Authorization: Bearer TOKEN`. Tokens are compared in constant time and
//! never logged; a caller is known to handlers by the token's name, which owns its sessions.

use super::error::ApiError;
use axum::extract::{Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::path::Path;
use std::sync::Arc;
use subtle::ConstantTimeEq;

/// The accepted tokens, by name.
#[derive(Clone)]
pub struct Tokens {
    entries: Vec<(String, Vec<u8>)>,
    protect_metrics: bool,
}

/// Who is calling: the token's name, or `None` when authentication is off.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Caller(pub Option<String>);

impl Caller {
    /// Whether this caller may see a session owned by `owner`: always without
    /// authentication, else only its own.
    #[must_use]
    pub fn may_see(&self, owner: Option<&String>) -> bool {
        self.0.is_none() || self.0.as_ref() == owner
    }
}

impl Tokens {
    /// Reads a tokens file: one token per line, optionally `NAME TOKEN`; blank lines and `#`
    /// comments are skipped. A token without a name is named `token-LINE`. Names own
    /// sessions, so two lines with one name (given, or given and generated) or one token are
    /// refused: they would make two callers one owner.
    ///
    /// # Errors
    /// A one-line cause when the file cannot be read, holds no token, or repeats a name or a
    /// token.
    pub fn load(path: &Path, protect_metrics: bool) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read tokens file {}: {e}", path.display()))?;
        let entries: Vec<(String, Vec<u8>)> = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
            .map(
                |(i, l)| match l.split_whitespace().collect::<Vec<_>>()[..] {
                    [name, token] => (name.to_owned(), token.as_bytes().to_vec()),
                    _ => (format!("token-{}", i + 1), l.trim().as_bytes().to_vec()),
                },
            )
            .collect();
        if entries.is_empty() {
            return Err(format!("tokens file {} holds no token", path.display()));
        }
        for (i, (name, token)) in entries.iter().enumerate() {
            for (other, other_token) in &entries[..i] {
                if other == name {
                    return Err(format!(
                        "tokens file {} names two tokens `{name}` (a token without a name on line N is named `token-N`)",
                        path.display()
                    ));
                }
                if other_token == token {
                    return Err(format!(
                        "tokens file {} gives one token to `{other}` and `{name}`",
                        path.display()
                    ));
                }
            }
        }
        Ok(Tokens {
            entries,
            protect_metrics,
        })
    }

    /// A digest of every name and token: a secret that replicas reading the same file share
    /// (it salts the opaque ids of other tenants' aircraft).
    #[must_use]
    pub fn fingerprint(&self) -> Vec<u8> {
        use sha2::{Digest, Sha256};
        let mut digest = Sha256::new();
        for (name, token) in &self.entries {
            digest.update(name.as_bytes());
            digest.update([0]);
            digest.update(token);
            digest.update([0]);
        }
        digest.finalize().to_vec()
    }

    /// The name of `presented`, checking every token in constant time.
    fn identify(&self, presented: &[u8]) -> Option<String> {
        let mut found = None;
        for (name, token) in &self.entries {
            if bool::from(token.as_slice().ct_eq(presented)) {
                found = Some(name.clone());
            }
        }
        found
    }

    fn guards(&self, path: &str) -> bool {
        path.starts_with("/v1/") || (self.protect_metrics && path == "/metrics")
    }
}

/// Middleware: attaches the [`Caller`], refusing guarded routes without a valid token.
pub async fn authenticate(
    State(tokens): State<Option<Arc<Tokens>>>,
    mut request: Request,
    next: Next,
) -> Response {
    let caller = match &tokens {
        None => Caller(None),
        Some(tokens) if !tokens.guards(request.uri().path()) => Caller(None),
        Some(tokens) => {
            let presented = request
                .headers()
                .get(header::AUTHORIZATION)
                .and_then(|v| v.to_str().ok())
                .and_then(bearer_token);
            match presented.and_then(|p| tokens.identify(p.as_bytes())) {
                Some(name) => Caller(Some(name)),
                None => return unauthorized(),
            }
        }
    };
    request.extensions_mut().insert(caller);
    next.run(request).await
}

/// The token of an `Authorization: Bearer TOKEN` value; the scheme is case-insensitive
/// (RFC 9110 §11.1).
fn bearer_token(value: &str) -> Option<&str> {
    let (scheme, token) = value.trim().split_once(' ')?;
    scheme
        .eq_ignore_ascii_case("bearer")
        .then(|| token.trim_start())
        .filter(|t| !t.is_empty())
}

fn unauthorized() -> Response {
    let mut response = ApiError::new(
        StatusCode::UNAUTHORIZED,
        "unauthorized",
        "this route needs `Authorization: Bearer TOKEN` with a valid token",
    )
    .into_response();
    response.headers_mut().insert(
        header::WWW_AUTHENTICATE,
        HeaderValue::from_static("Bearer realm=\"uav-planner\""),
    );
    response
}
