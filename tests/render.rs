//! The Render RPC against the real server: the frame's size and bytes, the default
//! size, bad sizes and indices named, another principal's handle not found, a frame
//! that changes as the env steps, and a rock-pile env drawn.

mod common;

use common::{client, create, reset, st14, start, step, token_client};
use loader_gym_server::pb::{self, AutoresetMode, EnvConfig};
use loader_gym_server::{Limits, ServeConfig, Tokens};
use tonic::Code;

fn req(handle: &str, env_index: u32, width: u32, height: u32) -> pb::RenderRequest {
    pb::RenderRequest { handle: handle.into(), env_index, width, height }
}

#[tokio::test]
async fn a_frame_is_height_x_width_x_3_and_changes_as_the_env_steps() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let h = create(&mut c, st14(AutoresetMode::NextStep), 2).await;
    reset(&mut c, &h, Some(3)).await;
    let first = c.render(req(&h, 1, 0, 0)).await.unwrap().into_inner();
    assert_eq!((first.width, first.height), (480, 240), "the default size");
    assert_eq!(first.rgb.len(), 480 * 240 * 3);
    let small = c.render(req(&h, 0, 64, 48)).await.unwrap().into_inner();
    assert_eq!((small.width, small.height, small.rgb.len()), (64, 48, 64 * 48 * 3));
    // Curl for two seconds of control steps: the bucket moves, so the picture does.
    for _ in 0..40 {
        step(&mut c, &h, vec![1.0, 1.0]).await.unwrap();
    }
    let later = c.render(req(&h, 1, 0, 0)).await.unwrap().into_inner();
    let changed = first.rgb.chunks(3).zip(later.rgb.chunks(3)).filter(|(a, b)| a != b).count();
    assert!(changed > 200, "{changed} pixels changed");
}

#[tokio::test]
async fn bad_sizes_and_indices_are_named_and_foreign_handles_not_found() {
    let s = start(Limits { max_message_bytes: 1 << 20, ..Limits::default() }).await;
    let mut c = client(&s).await;
    let h = create(&mut c, st14(AutoresetMode::NextStep), 2).await;
    reset(&mut c, &h, Some(1)).await;
    let e = c.render(req(&h, 2, 0, 0)).await.unwrap_err();
    assert!(e.code() == Code::InvalidArgument && e.message() == "env_index = 2: allowed 0 to 1", "{}", e.message());
    let e = c.render(req(&h, 0, 31, 100)).await.unwrap_err();
    assert!(e.code() == Code::InvalidArgument && e.message() == "width = 31: allowed 32 to 2048 pixels", "{}", e.message());
    let e = c.render(req(&h, 0, 100, 4_000_000)).await.unwrap_err();
    assert!(e.code() == Code::InvalidArgument && e.message().starts_with("height = 4000000"), "{}", e.message());
    // 1024 x 1024 x 3 bytes do not fit a 1 MiB message.
    let e = c.render(req(&h, 0, 1024, 1024)).await.unwrap_err();
    assert!(e.code() == Code::ResourceExhausted && e.message().contains("message limit"), "{}", e.message());
    let e = c.render(req("nope", 0, 0, 0)).await.unwrap_err();
    assert_eq!(e.code(), Code::NotFound);
    // The handle still renders after every refusal.
    c.render(req(&h, 0, 0, 0)).await.unwrap();
}

#[tokio::test]
async fn another_principals_handle_is_not_found() {
    let (a, b) = ("a".repeat(24), "b".repeat(24));
    let tokens = Tokens::parse(&format!("alice {a}\nbob {b}\n")).unwrap();
    let s = start(ServeConfig { tokens: Some(tokens), ..Default::default() }).await;
    let (mut alice, mut bob) = (token_client(&s, &a).await, token_client(&s, &b).await);
    let made = alice.create_envs(pb::CreateEnvsRequest { config: Some(st14(AutoresetMode::NextStep)), num_envs: 1 }).await.unwrap();
    let h = made.into_inner().handle;
    alice.reset(pb::ResetRequest { handle: h.clone(), seed: Some(1), mask: vec![], ..Default::default() }).await.unwrap();
    alice.render(req(&h, 0, 0, 0)).await.unwrap();
    assert_eq!(bob.render(req(&h, 0, 0, 0)).await.unwrap_err().code(), Code::NotFound);
}

#[tokio::test]
async fn a_rock_pile_env_renders() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let h = create(&mut c, EnvConfig { pile_model: "rocks".into(), ..st14(AutoresetMode::NextStep) }, 1).await;
    reset(&mut c, &h, Some(1)).await;
    let f = c.render(req(&h, 0, 0, 0)).await.unwrap().into_inner();
    // The fragment colour is in the picture.
    let rock = loader_gym_render::PALETTE[loader_gym_render::colour::FRAGMENT as usize];
    let n = f.rgb.chunks(3).filter(|p| *p == rock).count();
    assert!(n > 1000, "{n} pixels of rock");
}
