//! What the server admits: env counts, batch size, message size, memory, per-client
//! quotas, Evaluates, connections and streams, and the transport's timers. Plain
//! data, validated once by the command line.

use std::time::Duration;

/// Server limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Envs alive at once, over all handles.
    pub max_envs: usize,
    /// Envs per handle.
    pub max_batch: usize,
    /// Largest gRPC message, either way [bytes].
    pub max_message_bytes: usize,
    /// A handle unused this long is freed.
    pub idle_timeout: Duration,
    /// Envs one principal may hold at once.
    pub max_envs_per_client: usize,
    /// Memory the envs may take, by the estimates of `env_cost_bytes` [bytes].
    pub memory_budget_bytes: u64,
    /// Evaluate calls running at once.
    pub max_evaluates: usize,
    /// Episodes requested by the running Evaluate calls, in all.
    pub max_evaluate_episodes: u64,
    /// Open connections at once; more are closed on accept.
    pub max_connections: usize,
    /// Open connections from one IP address at once, within `max_connections`; more
    /// from it are closed on accept, so one peer cannot take every slot.
    pub max_connections_per_peer: usize,
    /// Concurrent streams (calls) per connection.
    pub max_streams_per_connection: u32,
    /// A new connection must send its first bytes within this.
    pub handshake_timeout: Duration,
    /// HTTP/2 ping interval on idle connections.
    pub keepalive_interval: Duration,
    /// A connection whose ping is not answered within this is closed.
    pub keepalive_timeout: Duration,
    /// Longest unary call.
    pub request_timeout: Duration,
    /// Handles created on a connection that closed are freed after this, unless the
    /// same principal uses them again from another connection.
    pub orphan_grace: Duration,
    /// On shutdown, open Session streams get this long before UNAVAILABLE.
    pub shutdown_grace: Duration,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_envs: 4096,
            max_batch: 1024,
            max_message_bytes: 64 << 20,
            idle_timeout: Duration::from_secs(600),
            max_envs_per_client: 2048,
            memory_budget_bytes: 8 << 30,
            max_evaluates: 4,
            max_evaluate_episodes: 1_000_000,
            max_connections: 256,
            max_connections_per_peer: 128,
            max_streams_per_connection: 64,
            handshake_timeout: Duration::from_secs(10),
            keepalive_interval: Duration::from_secs(10),
            keepalive_timeout: Duration::from_secs(20),
            request_timeout: Duration::from_secs(600),
            orphan_grace: Duration::from_secs(30),
            shutdown_grace: Duration::from_secs(5),
        }
    }
}
