//! The gate every call passes: bearer-token authentication (when the server has
//! tokens) that names the call's principal, the status a size limit answers, and
//! the notice of a TLS connection's first call (`FirstCalls`).
//!
//! Health checks pass without a token (they say only whether the server serves).
//! tonic answers a message over the size limit with OUT_OF_RANGE; gRPC's status
//! table gives RESOURCE_EXHAUSTED for it, so the gate rewrites that status, in a
//! trailers-only response's headers and in a stream's trailers alike.

use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};

use bytes::Bytes;
use http::HeaderMap;
use http_body::{Body as HttpBody, Frame};
use tonic::body::Body;
use tonic::{Code, Status};

use crate::conn::FirstCalls;
use crate::principal::Principal;
use crate::tokens::Tokens;

/// Paths served without a token.
const OPEN_PREFIX: &str = "/grpc.health.v1.Health/";

/// The layer.
#[derive(Clone)]
pub struct Gate {
    tokens: Option<Arc<Tokens>>,
    first_calls: FirstCalls,
}

impl Gate {
    /// A gate that admits calls carrying one of `tokens`, or everyone when `None`,
    /// and reports each connection's first call to `first_calls`.
    pub fn new(tokens: Option<Tokens>, first_calls: FirstCalls) -> Self {
        Gate { tokens: tokens.map(Arc::new), first_calls }
    }
}

impl<S> tower::Layer<S> for Gate {
    type Service = GateService<S>;
    fn layer(&self, inner: S) -> Self::Service {
        GateService { inner, tokens: self.tokens.clone(), first_calls: self.first_calls.clone() }
    }
}

/// The gate around a service.
#[derive(Clone)]
pub struct GateService<S> {
    inner: S,
    tokens: Option<Arc<Tokens>>,
    first_calls: FirstCalls,
}

/// The peer a request came from, over plaintext or TLS.
fn peer_of<B>(req: &http::Request<B>) -> Option<std::net::SocketAddr> {
    use tonic::transport::server::{TcpConnectInfo, TlsConnectInfo};
    let x = req.extensions();
    x.get::<TlsConnectInfo<TcpConnectInfo>>()
        .and_then(|t| t.get_ref().remote_addr)
        .or_else(|| x.get::<TcpConnectInfo>().and_then(|t| t.remote_addr))
}

/// The principal a request acts as, or the status that refuses it.
fn authenticate<B>(tokens: &Option<Arc<Tokens>>, req: &http::Request<B>) -> Result<Principal, Status> {
    let Some(tokens) = tokens else { return Ok(Principal::anonymous()) };
    let Some(value) = req.headers().get(http::header::AUTHORIZATION) else {
        return Err(Status::unauthenticated("this server requires a bearer token: send metadata `authorization: Bearer <token>`"));
    };
    let token = value.as_bytes().strip_prefix(b"Bearer ").unwrap_or(&[]);
    tokens.principal(token).ok_or_else(|| Status::unauthenticated("the bearer token is not one this server accepts"))
}

/// Whether a status is tonic's answer to a message over the size limit.
fn is_size_limit(headers: &HeaderMap) -> bool {
    headers.get(Status::GRPC_STATUS).is_some_and(|v| v.as_bytes() == b"11")
        && Status::from_header_map(headers)
            .is_some_and(|s| s.code() == Code::OutOfRange && s.message().contains("message length too large"))
}

fn rewrite(headers: &mut HeaderMap) {
    if is_size_limit(headers) {
        headers.insert(Status::GRPC_STATUS, http::HeaderValue::from_static("8"));
    }
}

impl<S, B> tower::Service<http::Request<B>> for GateService<S>
where
    S: tower::Service<http::Request<B>, Response = http::Response<Body>> + Clone + Send + 'static,
    S::Future: Send + 'static,
    B: Send + 'static,
{
    type Response = http::Response<Body>;
    type Error = S::Error;
    type Future = Pin<Box<dyn std::future::Future<Output = Result<Self::Response, Self::Error>> + Send>>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), Self::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, mut req: http::Request<B>) -> Self::Future {
        if let Some(peer) = peer_of(&req) {
            self.first_calls.arrived(peer);
        }
        if !req.uri().path().starts_with(OPEN_PREFIX) {
            match authenticate(&self.tokens, &req) {
                Ok(p) => {
                    req.extensions_mut().insert(p);
                }
                Err(status) => return Box::pin(async move { Ok(status.into_http()) }),
            }
        }
        // The ready service handles this call; a clone takes its place.
        let clone = self.inner.clone();
        let mut inner = std::mem::replace(&mut self.inner, clone);
        Box::pin(async move {
            let resp = inner.call(req).await?;
            let (mut parts, body) = resp.into_parts();
            rewrite(&mut parts.headers);
            Ok(http::Response::from_parts(parts, Body::new(Trailers { inner: body })))
        })
    }
}

/// A response body whose trailers are rewritten.
struct Trailers {
    inner: Body,
}

impl HttpBody for Trailers {
    type Data = Bytes;
    type Error = Status;

    fn poll_frame(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Option<Result<Frame<Bytes>, Status>>> {
        match Pin::new(&mut self.inner).poll_frame(cx) {
            Poll::Ready(Some(Ok(frame))) => Poll::Ready(Some(Ok(match frame.into_trailers() {
                Ok(mut t) => {
                    rewrite(&mut t);
                    Frame::trailers(t)
                }
                Err(frame) => frame,
            }))),
            other => other,
        }
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> http_body::SizeHint {
        self.inner.size_hint()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_size_limit_status_becomes_resource_exhausted_and_others_stay() {
        let mut h = HeaderMap::new();
        Status::out_of_range("Error, decoded message length too large: found 9 bytes, the limit is: 4 bytes").add_header(&mut h).unwrap();
        rewrite(&mut h);
        assert_eq!(Status::from_header_map(&h).unwrap().code(), Code::ResourceExhausted);
        let mut other = HeaderMap::new();
        Status::out_of_range("seed: too large").add_header(&mut other).unwrap();
        rewrite(&mut other);
        assert_eq!(Status::from_header_map(&other).unwrap().code(), Code::OutOfRange);
    }

    #[test]
    fn a_missing_or_wrong_token_is_unauthenticated() {
        let tokens = Some(Arc::new(Tokens::parse("alice 0123456789abcdef0123").unwrap()));
        let req = |auth: Option<&str>| {
            let mut b = http::Request::builder().uri("/loadergym.v3.LoaderGym/Step");
            if let Some(a) = auth {
                b = b.header("authorization", a);
            }
            b.body(()).unwrap()
        };
        assert_eq!(authenticate(&tokens, &req(None)).unwrap_err().code(), Code::Unauthenticated);
        assert_eq!(authenticate(&tokens, &req(Some("Bearer nope"))).unwrap_err().code(), Code::Unauthenticated);
        assert_eq!(authenticate(&tokens, &req(Some("0123456789abcdef0123"))).unwrap_err().code(), Code::Unauthenticated);
        assert_eq!(authenticate(&tokens, &req(Some("Bearer 0123456789abcdef0123"))).unwrap(), Principal("alice".into()));
        assert_eq!(authenticate(&None, &req(None)).unwrap(), Principal::anonymous());
    }
}
