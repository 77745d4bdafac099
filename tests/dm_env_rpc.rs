//! dm_env_rpc v1 over the real server, from a tonic client: the same seed gives the
//! same observations on two streams, a stream's worlds are freed when it ends, and
//! errors travel in-band on a stream that goes on serving. (DeepMind's compliance
//! suite runs against the binary in the Python tests.)

mod common;

use std::time::Duration;

use common::{channel, client, eventually, server_info, start};
use loader_gym_server::Limits;
use loader_gym_server::dm::pb::environment_client::EnvironmentClient;
use loader_gym_server::dm::pb::environment_request::Payload as Q;
use loader_gym_server::dm::pb::environment_response::Payload as A;
use loader_gym_server::dm::pb::tensor::{Payload, StringArray};
use loader_gym_server::dm::pb::{self, EnvironmentRequest, Tensor};
use tokio::sync::mpsc;
use tokio_stream::StreamExt;
use tokio_stream::wrappers::ReceiverStream;

struct Stream {
    tx: mpsc::Sender<EnvironmentRequest>,
    rx: tonic::Streaming<pb::EnvironmentResponse>,
}

impl Stream {
    async fn open(addr: &str) -> Stream {
        let (tx, rx) = mpsc::channel(8);
        let mut c = EnvironmentClient::new(channel(addr).await);
        let rx = c.process(ReceiverStream::new(rx)).await.unwrap().into_inner();
        Stream { tx, rx }
    }

    async fn send(&mut self, q: Q) -> A {
        self.tx.send(EnvironmentRequest { payload: Some(q) }).await.unwrap();
        self.rx.next().await.unwrap().unwrap().payload.unwrap()
    }
}

fn string(s: &str) -> Tensor {
    Tensor { payload: Some(Payload::Strings(StringArray { array: vec![s.into()] })), shape: vec![] }
}

fn seed(s: i64) -> Tensor {
    Tensor { payload: Some(Payload::Int64s(pb::tensor::Int64Array { array: vec![s] })), shape: vec![] }
}

/// A world on `s`, joined with `seed`; the observations of its first 30 steps.
async fn dig(s: &mut Stream, seed_value: i64) -> Vec<Vec<f32>> {
    let A::CreateWorld(w) = s.send(Q::CreateWorld(pb::CreateWorldRequest { settings: [("machine".into(), string("r520s"))].into() })).await
    else {
        panic!("no world")
    };
    let A::JoinWorld(j) =
        s.send(Q::JoinWorld(pb::JoinWorldRequest { world_name: w.world_name, settings: [("seed".into(), seed(seed_value))].into() })).await
    else {
        panic!("not joined")
    };
    let specs = j.specs.unwrap();
    let mut uids: Vec<u64> = specs.observations.keys().copied().collect();
    uids.sort();
    let mut out = Vec::new();
    for _ in 0..30 {
        let actions = [(1, Tensor { payload: Some(Payload::Floats(pb::tensor::FloatArray { array: vec![0.5] })), shape: vec![] })].into();
        let A::Step(r) = s.send(Q::Step(pb::StepRequest { actions, requested_observations: uids.clone() })).await else {
            panic!("no step")
        };
        out.push(
            uids.iter()
                .flat_map(|u| match &r.observations[u].payload {
                    Some(Payload::Floats(f)) => f.array.clone(),
                    _ => panic!("float observations"),
                })
                .collect(),
        );
    }
    out
}

#[tokio::test]
async fn the_same_seed_digs_the_same_on_two_streams_and_worlds_die_with_their_stream() {
    let s = start(Limits::default()).await;
    let (mut a, mut b) = (Stream::open(&s.addr).await, Stream::open(&s.addr).await);
    let (x, y) = (dig(&mut a, 42).await, dig(&mut b, 42).await);
    assert_eq!(x, y, "bit-identical observations");
    assert_ne!(x[0], x[29], "the dig moved");
    let mut c = client(&s).await;
    assert_eq!(server_info(&mut c).await.live_handles, 2);
    // An error in-band, then the stream goes on: an action out of range.
    let bad = [(1, Tensor { payload: Some(Payload::Floats(pb::tensor::FloatArray { array: vec![7.0] })), shape: vec![] })].into();
    let A::Error(e) = a.send(Q::Step(pb::StepRequest { actions: bad, requested_observations: vec![] })).await else { panic!("no error") };
    assert!(e.message.contains("actions[uid 1] (bucket_valve) = 7: allowed [-1, 1]"), "{}", e.message);
    assert!(matches!(a.send(Q::LeaveWorld(pb::LeaveWorldRequest {})).await, A::LeaveWorld(_)));
    drop(a);
    drop(b);
    assert!(
        eventually(Duration::from_secs(5), || {
            let mut c = c.clone();
            async move { server_info(&mut c).await.live_handles == 0 }
        })
        .await,
        "the streams' worlds are freed"
    );
}
