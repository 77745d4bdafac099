//! Who is calling: the name of the bearer token a request carried, or anonymous
//! when the server has no tokens; and over which connection (its peer address).

/// The caller's identity; handles are bound to it.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Principal(pub String);

impl Principal {
    /// The caller of a server without authentication.
    pub fn anonymous() -> Self {
        Principal("anonymous".into())
    }
}

/// One client connection: its peer address ("ip:port"), unique while it is open.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ConnId(pub String);

/// A caller and the connection its request came on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Caller {
    /// Who.
    pub principal: Principal,
    /// Over which connection, when known.
    pub conn: Option<ConnId>,
}

impl Caller {
    /// An anonymous caller on no known connection (in-process use, tests).
    pub fn local() -> Self {
        Caller { principal: Principal::anonymous(), conn: None }
    }
}
