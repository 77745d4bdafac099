//! Regression tests of the security and transport defects of issue #14: handles
//! bound to their owner, per-client quotas, bearer tokens, TLS (and client
//! certificates), a frozen client's envs, idle and surplus connections, and SIGTERM
//! on the real binary with streams open.

mod common;

use std::io::{BufRead, BufReader, Read};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use common::{Bearer, TokenClient, channel, client, eventually, server_info, st14, start, token_client};
use loader_gym_server::pb::loader_gym_client::LoaderGymClient;
use loader_gym_server::pb::{self, AutoresetMode};
use loader_gym_server::{Limits, ServeConfig, TlsFiles, Tokens};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tonic::Code;
use tonic::transport::{Certificate, ClientTlsConfig, Endpoint, Identity};

const ALICE: &str = "alice-0123456789abcdef";
const BOB: &str = "bob-0123456789abcdef00";

fn tokens() -> Tokens {
    Tokens::parse(&format!("alice {ALICE}\nbob {BOB}\n")).unwrap()
}

fn create_req(n: u32) -> pb::CreateEnvsRequest {
    pb::CreateEnvsRequest { config: Some(st14(AutoresetMode::NextStep)), num_envs: n }
}

/// Defect 6: handles were sequential and anyone's; one client could take every env;
/// there was no authentication.
#[tokio::test]
async fn tokens_name_principals_that_alone_reach_their_handles_within_their_quota() {
    let limits = Limits { max_envs_per_client: 4, ..Limits::default() };
    let s = start(ServeConfig { limits, tokens: Some(tokens()), ..Default::default() }).await;
    // No token, a wrong one, a bare one: UNAUTHENTICATED; health needs none.
    let e = client(&s).await.get_server_info(pb::GetServerInfoRequest {}).await.unwrap_err();
    assert_eq!(e.code(), Code::Unauthenticated, "{}", e.message());
    let e = token_client(&s, "not-a-token-at-all").await.get_server_info(pb::GetServerInfoRequest {}).await.unwrap_err();
    assert_eq!(e.code(), Code::Unauthenticated);
    let mut health = tonic_health::pb::health_client::HealthClient::new(channel(&s.addr).await);
    health.check(tonic_health::pb::HealthCheckRequest { service: String::new() }).await.unwrap();

    let (mut alice, mut bob) = (token_client(&s, ALICE).await, token_client(&s, BOB).await);
    let me = alice.get_server_info(pb::GetServerInfoRequest {}).await.unwrap().into_inner();
    assert_eq!((me.principal.as_str(), me.requires_token, me.max_envs_per_client), ("alice", true, 4));
    let h = alice.create_envs(create_req(2)).await.unwrap().into_inner().handle;
    assert!(h.len() == 32 && h.chars().all(|c| c.is_ascii_hexdigit()), "{h}");
    // Bob cannot reset, step or close Alice's handle: to him it does not exist.
    let e = bob.reset(pb::ResetRequest { handle: h.clone(), seed: Some(1), mask: vec![], ..Default::default() }).await.unwrap_err();
    assert_eq!(e.code(), Code::NotFound);
    let e = bob.step(pb::StepRequest { handle: h.clone(), actions: vec![0.0, 0.0], ..Default::default() }).await.unwrap_err();
    assert_eq!(e.code(), Code::NotFound);
    let e = bob.close(pb::CloseRequest { handle: h.clone() }).await.unwrap_err();
    assert_eq!(e.code(), Code::NotFound);
    alice.reset(pb::ResetRequest { handle: h.clone(), seed: Some(1), mask: vec![], ..Default::default() }).await.unwrap();
    alice.step(pb::StepRequest { handle: h.clone(), actions: vec![0.0, 0.0], ..Default::default() }).await.unwrap();
    // Alice's quota is 4 envs; Bob's is his own.
    alice.create_envs(create_req(2)).await.unwrap();
    let e = alice.create_envs(create_req(1)).await.unwrap_err();
    assert!(e.code() == Code::ResourceExhausted && e.message().contains("holds 4 envs"), "{}", e.message());
    bob.create_envs(create_req(4)).await.unwrap();
    alice.close(pb::CloseRequest { handle: h }).await.unwrap();
    alice.create_envs(create_req(2)).await.unwrap();
}

/// #51 item 8: two principals at their 2,048 filled the server's 4,096; a third was
/// refused. A principal beside others may hold a share that leaves room for one more.
#[tokio::test]
async fn principals_share_the_env_cap_so_one_more_finds_room() {
    let tokens = Tokens::parse(&format!("alice {ALICE}\nbob {BOB}\ncarol carol-0123456789abcdef\n")).unwrap();
    let limits = Limits { max_envs: 12, max_envs_per_client: 12, max_batch: 12, ..Limits::default() };
    let s = start(ServeConfig { limits, tokens: Some(tokens), ..Default::default() }).await;
    let (mut alice, mut bob) = (token_client(&s, ALICE).await, token_client(&s, BOB).await);
    let mut carol = token_client(&s, "carol-0123456789abcdef").await;
    // Alone, Alice may take her quota; she takes 6.
    alice.create_envs(create_req(6)).await.unwrap();
    // Beside Alice, Bob's share is 12 / 3 = 4.
    bob.create_envs(create_req(4)).await.unwrap();
    let e = bob.create_envs(create_req(1)).await.unwrap_err();
    assert!(e.code() == Code::ResourceExhausted && e.message().contains("may hold 4"), "{}", e.message());
    // So Carol finds room: beside two, 12 / 4 = 3, and 2 are free.
    carol.create_envs(create_req(2)).await.unwrap();
}

/// #51 item 12: every principal saw the whole server's load and other principals'
/// envs, handles, sessions and memory in `GetServerInfo`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_principal_sees_its_own_load_and_the_servers_capacity_only() {
    let s = start(ServeConfig { tokens: Some(tokens()), ..Default::default() }).await;
    let (mut alice, mut bob) = (token_client(&s, ALICE).await, token_client(&s, BOB).await);
    let info = |mut c: TokenClient| async move { c.get_server_info(pb::GetServerInfoRequest {}).await.unwrap().into_inner() };
    alice.create_envs(create_req(2)).await.unwrap();
    alice.create_envs(create_req(1)).await.unwrap();
    bob.create_envs(create_req(1)).await.unwrap();
    let (_tx, rx) = tokio::sync::mpsc::channel::<pb::SessionRequest>(1);
    let _session = bob.session(tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap().into_inner();
    let eval = pb::EvaluateRequest { machine: "st14".into(), policy: "case3".into(), seed: 1, episodes: 10_000, ..Default::default() };
    let _evaluate = bob.evaluate(eval).await.unwrap().into_inner();
    let (a, b) = (info(alice.clone()).await, info(bob.clone()).await);
    assert_eq!((a.live_envs, a.live_handles, a.sessions, a.running_evaluates), (3, 2, 0, 0), "alice's own");
    assert_eq!((b.live_envs, b.live_handles, b.sessions, b.running_evaluates), (1, 1, 1, 1), "bob's own");
    assert!(a.memory_used_bytes > b.memory_used_bytes && b.memory_used_bytes > 0, "{} {}", a.memory_used_bytes, b.memory_used_bytes);
    // Capacity is the server's; the count of connections (not anyone's) is not shown.
    assert_eq!((a.max_envs, a.memory_budget_bytes), (b.max_envs, b.memory_budget_bytes));
    assert_eq!((a.connections, b.connections), (0, 0));
    assert!(a.max_connections > 0);
}

struct Pki {
    ca: String,
    ca_der: Vec<u8>,
    server: (String, String),
    client: (String, String),
}

fn pki() -> Pki {
    use rcgen::{BasicConstraints, CertificateParams, IsCa, Issuer, KeyPair};
    let ca_key = KeyPair::generate().unwrap();
    let mut ca_params = CertificateParams::new(Vec::<String>::new()).unwrap();
    ca_params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    let ca = ca_params.self_signed(&ca_key).unwrap();
    let issuer = Issuer::new(ca_params, ca_key);
    let leaf = |name: &str| {
        let key = KeyPair::generate().unwrap();
        let cert = CertificateParams::new(vec![name.to_string()]).unwrap().signed_by(&key, &issuer).unwrap();
        (cert.pem(), key.serialize_pem())
    };
    Pki { ca: ca.pem(), ca_der: ca.der().to_vec(), server: leaf("localhost"), client: leaf("client.loader-gym") }
}

async fn tls_channel(
    s: &common::Server,
    ca: &str,
    identity: Option<&(String, String)>,
) -> Result<tonic::transport::Channel, tonic::transport::Error> {
    let mut tls = ClientTlsConfig::new().ca_certificate(Certificate::from_pem(ca)).domain_name("localhost");
    if let Some((cert, key)) = identity {
        tls = tls.identity(Identity::from_pem(cert, key));
    }
    let addr = s.addr.replace("http://", "https://");
    Endpoint::from_shared(addr).unwrap().tls_config(tls)?.connect().await
}

/// #51 item 4: 256 sockets that finished the TLS handshake and sent nothing were all
/// open at 300 s (the deadline counted the handshake's bytes as the preface).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_tls_connection_that_makes_no_call_is_closed_at_the_handshake_deadline() {
    use tokio_rustls::rustls::{self, pki_types::CertificateDer, pki_types::ServerName};
    let p = pki();
    let tls = TlsFiles { cert_pem: p.server.0.clone().into(), key_pem: p.server.1.clone().into(), client_ca_pem: None };
    let limits = Limits { handshake_timeout: Duration::from_millis(500), ..Limits::default() };
    let s = start(ServeConfig { tls: Some(tls), limits, ..Default::default() }).await;
    let mut roots = rustls::RootCertStore::empty();
    roots.add(CertificateDer::from(p.ca_der.clone())).unwrap();
    // ring, as the server's tonic uses (`tls-ring`); rustls deprecates it only for
    // lacking post-quantum key exchange, which this handshake does not need.
    #[allow(deprecated)]
    let provider = Arc::new(rustls::crypto::ring::default_provider());
    let config = rustls::ClientConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .unwrap()
        .with_root_certificates(roots)
        .with_no_client_auth();
    let connector = tokio_rustls::TlsConnector::from(Arc::new(config));
    let tcp = TcpStream::connect(s.addr.trim_start_matches("http://")).await.unwrap();
    let mut silent = connector.connect(ServerName::try_from("localhost").unwrap(), tcp).await.expect("the TLS handshake completes");
    let mut b = [0u8; 256];
    let closed = tokio::time::timeout(Duration::from_secs(5), async {
        loop {
            match silent.read(&mut b).await {
                Ok(0) | Err(_) => return,
                Ok(_) => continue,
            }
        }
    })
    .await
    .is_ok();
    assert!(closed, "a TLS connection that made no call is still open");
    // A client that calls keeps its connection past the deadline and goes on calling.
    let mut c = LoaderGymClient::new(tls_channel(&s, &p.ca, None).await.unwrap());
    c.get_server_info(pb::GetServerInfoRequest {}).await.unwrap();
    tokio::time::sleep(Duration::from_millis(800)).await;
    let info = c.get_server_info(pb::GetServerInfoRequest {}).await.unwrap().into_inner();
    assert_eq!(info.connections, 1, "the silent connection is gone, the calling one open");
}

#[tokio::test]
async fn a_tls_client_works_end_to_end_and_a_plaintext_one_does_not() {
    let p = pki();
    let tls = TlsFiles { cert_pem: p.server.0.clone().into(), key_pem: p.server.1.clone().into(), client_ca_pem: None };
    let s = start(ServeConfig { tls: Some(tls), tokens: Some(tokens()), ..Default::default() }).await;
    let ch = tls_channel(&s, &p.ca, None).await.unwrap();
    let mut c = LoaderGymClient::with_interceptor(ch, Bearer(ALICE.into()));
    let h = c.create_envs(create_req(1)).await.unwrap().into_inner().handle;
    let r = c.reset(pb::ResetRequest { handle: h.clone(), seed: Some(3), mask: vec![], ..Default::default() }).await.unwrap().into_inner();
    assert_eq!(r.observations.len(), 14);
    c.step(pb::StepRequest { handle: h, actions: vec![0.5], ..Default::default() }).await.unwrap();
    // Plaintext HTTP/2 to the TLS port gets nothing served.
    let plain = Endpoint::from_shared(s.addr.clone()).unwrap().connect_timeout(Duration::from_secs(2)).timeout(Duration::from_secs(5));
    if let Ok(ch) = plain.connect().await {
        let mut c = LoaderGymClient::with_interceptor(ch, Bearer(ALICE.into()));
        assert!(c.get_server_info(pb::GetServerInfoRequest {}).await.is_err());
    }
    // A certificate from another CA is not trusted.
    assert!(tls_channel(&s, &pki().ca, None).await.is_err());
}

#[tokio::test]
async fn client_certificates_are_required_when_a_client_ca_is_given() {
    let p = pki();
    let tls =
        TlsFiles { cert_pem: p.server.0.clone().into(), key_pem: p.server.1.clone().into(), client_ca_pem: Some(p.ca.clone().into()) };
    let s = start(ServeConfig { tls: Some(tls), ..Default::default() }).await;
    let mut with = LoaderGymClient::new(tls_channel(&s, &p.ca, Some(&p.client)).await.unwrap());
    assert_eq!(with.get_server_info(pb::GetServerInfoRequest {}).await.unwrap().into_inner().principal, "anonymous");
    let refused = match tls_channel(&s, &p.ca, None).await {
        Err(_) => true,
        Ok(ch) => LoaderGymClient::new(ch).get_server_info(pb::GetServerInfoRequest {}).await.is_err(),
    };
    assert!(refused, "a client without a certificate was served");
}

/// A TCP proxy that can freeze: it stops forwarding but keeps both sockets open,
/// as a stopped client process's would be.
async fn freezable_proxy(to: String, frozen: Arc<AtomicBool>) -> String {
    let l = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = format!("http://{}", l.local_addr().unwrap());
    tokio::spawn(async move {
        while let Ok((inbound, _)) = l.accept().await {
            let outbound = TcpStream::connect(to.trim_start_matches("http://")).await.unwrap();
            let (ri, wi) = inbound.into_split();
            let (ro, wo) = outbound.into_split();
            for (mut r, mut w) in [
                (
                    Box::new(ri) as Box<dyn tokio::io::AsyncRead + Unpin + Send>,
                    Box::new(wo) as Box<dyn tokio::io::AsyncWrite + Unpin + Send>,
                ),
                (Box::new(ro), Box::new(wi)),
            ] {
                let frozen = frozen.clone();
                tokio::spawn(async move {
                    let mut buf = vec![0u8; 1 << 16];
                    loop {
                        let n = match r.read(&mut buf).await {
                            Ok(0) | Err(_) => return,
                            Ok(n) => n,
                        };
                        if frozen.load(Ordering::SeqCst) {
                            // Hold the sockets (owned by this task), forward nothing.
                            std::future::pending::<()>().await;
                        }
                        if w.write_all(&buf[..n]).await.is_err() {
                            return;
                        }
                    }
                });
            }
        }
    });
    addr
}

/// Defect 7: a frozen client kept its envs until the 600 s idle timeout.
/// Keepalive finds the dead peer; its handles go after the orphan grace.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_frozen_clients_envs_are_freed_after_keepalive_and_the_grace() {
    let limits = Limits {
        keepalive_interval: Duration::from_millis(200),
        keepalive_timeout: Duration::from_millis(300),
        orphan_grace: Duration::from_millis(300),
        ..Limits::default()
    };
    let s = start(limits).await;
    let frozen = Arc::new(AtomicBool::new(false));
    let proxy = freezable_proxy(s.addr.trim_start_matches("http://").to_string(), frozen.clone()).await;
    let mut far = LoaderGymClient::new(channel(&proxy).await);
    far.create_envs(create_req(3)).await.unwrap();
    let mut near = client(&s).await;
    assert_eq!(server_info(&mut near).await.live_envs, 3);
    frozen.store(true, Ordering::SeqCst);
    let freed = eventually(Duration::from_secs(10), || {
        let mut c = near.clone();
        async move { server_info(&mut c).await.live_envs == 0 }
    })
    .await;
    assert!(freed, "the frozen client's envs are still held");
}

/// Whether the server closes `s` within `limit` (whatever it sends first).
async fn closed_within(mut s: TcpStream, limit: Duration) -> bool {
    let mut b = [0u8; 256];
    tokio::time::timeout(limit, async {
        loop {
            match s.read(&mut b).await {
                Ok(0) | Err(_) => return,
                Ok(_) => continue,
            }
        }
    })
    .await
    .is_ok()
}

/// Defect 7: idle TCP connections were held open without limit.
#[tokio::test]
async fn silent_and_surplus_connections_are_closed() {
    let s = start(Limits { handshake_timeout: Duration::from_millis(300), ..Limits::default() }).await;
    let _ = client(&s).await;
    let addr = s.addr.trim_start_matches("http://").to_string();
    let silent = TcpStream::connect(&addr).await.unwrap();
    assert!(closed_within(silent, Duration::from_secs(5)).await, "a connection that sent nothing is still open");

    let s = start(Limits { max_connections: 3, ..Limits::default() }).await;
    let addr = s.addr.trim_start_matches("http://").to_string();
    let mut held = Vec::new();
    for _ in 0..3 {
        held.push(TcpStream::connect(&addr).await.unwrap());
    }
    tokio::time::sleep(Duration::from_millis(100)).await;
    let surplus = TcpStream::connect(&addr).await.unwrap();
    assert!(closed_within(surplus, Duration::from_secs(5)).await, "a fourth connection was kept");
    drop(held);
    let mut c = client(&s).await;
    assert!(
        eventually(Duration::from_secs(5), || {
            let mut c = c.clone();
            async move { c.get_server_info(pb::GetServerInfoRequest {}).await.is_ok_and(|i| i.into_inner().connections == 1) }
        })
        .await
    );
    let _ = server_info(&mut c).await;
}

/// #51 item 5: one peer could take every connection (the cap was global only).
#[tokio::test]
async fn one_address_cannot_take_every_connection() {
    let s = start(Limits { max_connections: 6, max_connections_per_peer: 2, ..Limits::default() }).await;
    let addr: std::net::SocketAddr = s.addr.trim_start_matches("http://").parse().unwrap();
    let from = |ip: &str| {
        let ip: std::net::IpAddr = ip.parse().unwrap();
        async move {
            let sock = tokio::net::TcpSocket::new_v4().unwrap();
            sock.bind(std::net::SocketAddr::new(ip, 0)).unwrap();
            sock.connect(addr).await.unwrap()
        }
    };
    let held = vec![from("127.0.0.1").await, from("127.0.0.1").await];
    tokio::time::sleep(Duration::from_millis(100)).await;
    assert!(closed_within(from("127.0.0.1").await, Duration::from_secs(5)).await, "a third connection from one address was kept");
    // Another address still gets in (the global cap has room).
    assert!(!closed_within(from("127.0.0.2").await, Duration::from_millis(500)).await, "another address was refused");
    drop(held);
    tokio::time::sleep(Duration::from_millis(100)).await;
    assert!(!closed_within(from("127.0.0.1").await, Duration::from_millis(500)).await, "its slots come back when it closes");
}

/// Kills the child on drop, so a failed test leaves no server behind.
struct Reaped(Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The real binary serving on a free port with a 1 s shutdown grace, and its address.
fn serve_with_grace_1s() -> (Reaped, String) {
    let mut child = Reaped(
        Command::new(env!("CARGO_BIN_EXE_loader-gym"))
            .args(["serve", "--listen", "127.0.0.1:0", "--shutdown-grace-s", "1"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let mut line = String::new();
    BufReader::new(child.0.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let addr = format!("http://{}", line.trim().strip_prefix("listening on ").expect("the address line"));
    (child, addr)
}

/// Defect 5, on the real binary: SIGTERM with a Session and an Evaluate open ends
/// both with UNAVAILABLE and the process exits.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_with_streams_open_ends_them_and_exits() {
    let (mut child, addr) = serve_with_grace_1s();
    let mut c = LoaderGymClient::new(channel(&addr).await);
    let (tx, rx) = tokio::sync::mpsc::channel(4);
    let mut session = c.session(tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap().into_inner();
    tx.send(pb::SessionRequest { request: Some(pb::session_request::Request::Create(create_req(1))) }).await.unwrap();
    session.message().await.unwrap().unwrap();
    let eval = pb::EvaluateRequest { machine: "st14".into(), policy: "case3".into(), seed: 1, episodes: 100_000, ..Default::default() };
    let mut evaluate = c.evaluate(eval).await.unwrap().into_inner();
    evaluate.message().await.unwrap().unwrap();
    assert!(Command::new("kill").args(["-TERM", &child.0.id().to_string()]).status().unwrap().success());
    let end = loop {
        match tokio::time::timeout(Duration::from_secs(20), evaluate.message()).await.expect("the Evaluate stream hung") {
            Ok(Some(_)) => continue,
            Ok(None) => panic!("the Evaluate ended OK"),
            Err(e) => break e,
        }
    };
    assert_eq!(end.code(), Code::Unavailable, "{}", end.message());
    let end = tokio::time::timeout(Duration::from_secs(20), session.message()).await.expect("the Session hung").unwrap_err();
    assert_eq!(end.code(), Code::Unavailable, "{}", end.message());
    drop(tx);
    let exited = eventually(Duration::from_secs(20), || {
        let done = child.0.try_wait().unwrap().is_some();
        async move { done }
    })
    .await;
    if !exited {
        let _ = child.0.kill();
    }
    let mut err = String::new();
    let _ = child.0.stderr.take().unwrap().read_to_string(&mut err);
    assert!(exited, "the server did not exit after SIGTERM: {err}");
    assert!(child.0.try_wait().unwrap().unwrap().success(), "{err}");
}

/// #51 item 6: with a Session building rock piles the process was alive 600 s after
/// SIGTERM (grace 3 s). Now it exits within the grace and 5 s, whatever runs.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_during_a_rock_pile_build_exits_within_the_grace_and_five_seconds() {
    let (mut child, addr) = serve_with_grace_1s();
    let mut c = LoaderGymClient::new(channel(&addr).await);
    let (tx, rx) = tokio::sync::mpsc::channel(4);
    let _session = c.session(tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap().into_inner();
    // Two R520S rock piles: tens of seconds of building on the compute pool.
    let rocks = pb::EnvConfig { machine: "r520s".into(), pile_model: "rocks".into(), ..Default::default() };
    tx.send(pb::SessionRequest {
        request: Some(pb::session_request::Request::Create(pb::CreateEnvsRequest { config: Some(rocks), num_envs: 2 })),
    })
    .await
    .unwrap();
    tokio::time::sleep(Duration::from_secs(1)).await;
    assert!(child.0.try_wait().unwrap().is_none());
    let sent = std::time::Instant::now();
    assert!(Command::new("kill").args(["-TERM", &child.0.id().to_string()]).status().unwrap().success());
    let exited = eventually(Duration::from_secs(30), || {
        let done = child.0.try_wait().unwrap().is_some();
        async move { done }
    })
    .await;
    let took = sent.elapsed();
    let mut err = String::new();
    if exited {
        let _ = child.0.stderr.take().unwrap().read_to_string(&mut err);
    }
    assert!(exited && took <= Duration::from_secs(6), "exit {:.1} s after SIGTERM (grace 1 s): {err}", took.as_secs_f64());
    drop(tx);
}
