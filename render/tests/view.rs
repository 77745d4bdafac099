//! The picture agrees with the plant: mid-dig, with the lip in the pile by the
//! plant's own account, the drawn lip lies under the drawn surface; frames change as
//! the bucket curls; the rock pile's fragments are drawn.

use std::sync::Arc;

use loader_gym_controllers::{Alc, alc_preset};
use loader_gym_episode::{Simulator, StudySetup};
use loader_gym_plant::PileModel;
use loader_gym_render::{Size, colour, draw};

fn sim(machine: &str) -> Simulator<Alc> {
    let setup = StudySetup::named(machine).unwrap();
    let p = setup.plant_params(PileModel::Reduced);
    let alc = alc_preset(&p.machine, setup.alc).unwrap();
    let period = alc.control_period_s;
    Simulator::new(Arc::new(p), Alc::new(alc), period, 3).unwrap()
}

fn surface_at(line: &[[f64; 2]], x: f64) -> f64 {
    let i = line.windows(2).position(|w| w[0][0] <= x && x <= w[1][0]).expect("x inside the drawn surface");
    let (a, b) = (line[i], line[i + 1]);
    a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0])
}

#[test]
fn the_drawn_lip_is_inside_the_drawn_pile_when_the_plant_says_so() {
    for machine in ["st14", "r520s"] {
        let mut s = sim(machine);
        let mut checked = 0;
        while s.time() < 40.0 && checked < 50 {
            let cmd = s.act();
            s.step(&cmd).unwrap();
            let t = *s.truth();
            if t.in_pile && t.depth_m > 0.2 {
                let v = s.plant().view();
                let top = surface_at(&v.pile_surface, v.lip[0]);
                assert!(
                    v.lip[1] < top,
                    "{machine} at {:.2} s: lip {:?} above the surface {top:.3} though {:.2} m deep",
                    s.time(),
                    v.lip,
                    t.depth_m
                );
                assert!(
                    (top - v.lip[1] - t.depth_m).abs() < 0.1,
                    "{machine}: drawn depth {:.3} vs the plant's {:.3}",
                    top - v.lip[1],
                    t.depth_m
                );
                checked += 1;
            }
        }
        assert!(checked > 10, "{machine}: only {checked} steps deep in the pile");
    }
}

#[test]
fn frames_change_as_the_bucket_curls() {
    let mut s = sim("st14");
    let size = Size::DEFAULT;
    let mut frames = Vec::new();
    let mut last_ext = f64::NAN;
    while s.time() < 60.0 && frames.len() < 2 {
        let cmd = s.act();
        s.step(&cmd).unwrap();
        let ext = s.truth().bucket_extension_m;
        // One frame early in the dig, one after the bucket cylinder extended 0.3 m more.
        if s.truth().in_pile && (frames.is_empty() || ext > last_ext + 0.3) {
            frames.push(draw(&s.plant().view(), size));
            last_ext = ext;
        }
    }
    assert_eq!(frames.len(), 2, "the bucket never curled 0.3 m of stroke");
    let changed = frames[0].pixels.iter().zip(&frames[1].pixels).filter(|(a, b)| a != b).count();
    assert!(changed > 200, "only {changed} pixels changed");
    assert_eq!(frames[0].rgb().len(), size.width * size.height * 3);
}

#[test]
fn the_rock_pile_is_drawn_as_its_fragments() {
    let p = StudySetup::named("st14").unwrap().plant_params(PileModel::Rocks);
    let plant = loader_gym_plant::Plant::new(p, 1).unwrap();
    let v = plant.view();
    assert!(v.pile_surface.is_empty());
    assert!(v.fragments.len() > 500, "{} fragments", v.fragments.len());
    let f = draw(&v, Size::DEFAULT);
    let rock = f.pixels.iter().filter(|&&c| c == colour::FRAGMENT || c == colour::OVERSIZE).count();
    assert!(rock > 2000, "{rock} pixels of rock");
}
