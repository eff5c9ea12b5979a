//! Property tests (proptest) of the scene parser and the sweep expansion: case counts, the
//! row-major order (last axis fastest), the round trip flat index <-> axis indices, the FREE
//! scenes' slot tables (what the GPU kernel indexes by), and that no mangled scene text makes
//! the parser panic.

mod common;
use proptest::prelude::*;
use common::Scene;
use softsweep::model::Model;
use softsweep::models::free::FreeModel;

type FreeScene = softsweep::sweep::Sweep<FreeModel>;

/// Parse scene text of whatever model it names.
fn parse_any(text: &str, file: &str, stem: &str) -> Result<(), softsweep::error::Error> {
    struct Go<'a>(&'a str, &'a str, &'a str);
    impl softsweep::models::Visit for Go<'_> {
        type Out = ();
        fn visit<M: Model>(self) -> Result<(), softsweep::error::Error> {
            softsweep::sweep::Sweep::<M>::parse(self.0, self.1, self.2)?;
            Ok(())
        }
    }
    softsweep::models::with_model(&softsweep::scene::model_name(text), file, Go(text, file, stem))
}

const ROBOT_KEYS: [(&str, f64, f64); 4] = [("valves.area2", 1e-6, 5e-5), ("valves.area3", 1e-6, 5e-5), ("input.amplitude", 20.0, 200.0), ("input.period", 0.5, 5.0)];

fn robot_scene(lens: &[usize]) -> Scene {
    let mut text = String::from("[solver]\nrtol = 1e-7\n");
    for (k, &n) in lens.iter().enumerate() {
        let (key, lo, hi) = ROBOT_KEYS[k];
        let vals: Vec<String> = (0..n).map(|i| format!("{:?}", lo + (hi - lo) * i as f64 / n as f64)).collect();
        text += &format!("[[sweep.axes]]\nkey = \"{key}\"\nvalues = [{}]\n", vals.join(", "));
    }
    Scene::parse(&common::scene("p", &text), "p.toml", "p").unwrap()
}

fn free_scene(order: &[usize], lens: &[usize]) -> FreeScene {
    let names = ["alpha", "beta", "gamma", "volume"];
    let mut text = String::from("model = \"free\"\n[free]\nunit = \"mm\"\nradius = 5.0\nlength = 300.0\n");
    for (slot, name) in names.iter().enumerate() {
        if !order.contains(&slot) {
            text += &format!("{name} = {}\n", if slot == 3 { 1.3 } else { 10.0 + 20.0 * slot as f64 });
        }
    }
    for (k, &slot) in order.iter().enumerate() {
        let vals: Vec<String> = (0..lens[k]).map(|i| if slot == 3 { format!("{:?}", 1.0 + 0.1 * i as f64) } else { format!("{:?}", -80.0 + 7.0 * i as f64) }).collect();
        text += &format!("[[sweep.axes]]\nkey = \"{}\"\nvalues = [{}]\n", names[slot], vals.join(", "));
    }
    FreeScene::parse(&text, "f.toml", "f").unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    #[test]
    fn robot_sweeps_expand_row_major_and_round_trip(lens in proptest::collection::vec(1usize..6, 1..=4), pick in 0.0f64..1.0) {
        let s = robot_scene(&lens);
        let n: usize = lens.iter().product();
        prop_assert_eq!(s.count(), n);
        let idx = ((n as f64 * pick) as usize).min(n - 1);
        let ix = s.space.indices(idx);
        for (k, &i) in ix.iter().enumerate() {
            prop_assert!(i < lens[k]);
            prop_assert_eq!(s.space.values(idx)[k], s.space.axes[k].values[i]);
        }
        let flat = ix.iter().zip(&lens).fold(0usize, |acc, (i, l)| acc * l + i);
        prop_assert_eq!(flat, idx);
        // The last axis varies fastest.
        if idx + 1 < n {
            let next = s.space.indices(idx + 1);
            let last = lens.len() - 1;
            if ix[last] + 1 < lens[last] {
                prop_assert_eq!(next[last], ix[last] + 1);
                prop_assert_eq!(&next[..last], &ix[..last]);
            } else {
                prop_assert_eq!(next[last], 0);
            }
        }
    }

    #[test]
    fn free_slot_tables_index_like_the_axes(perm in Just([0usize, 1, 2, 3]).prop_shuffle(), k in 1usize..=4, lens in proptest::collection::vec(1usize..5, 4), pick in 0.0f64..1.0) {
        let order = &perm[..k];
        let s = free_scene(order, &lens[..k]);
        let n = s.count();
        prop_assert_eq!(n, lens[..k].iter().product::<usize>());
        let idx = ((n as f64 * pick) as usize).min(n - 1);
        let tables = softsweep::models::free::cpu::slot_tables(&s.space, s.model.base());
        let v = s.params(idx).fixed;
        for (slot, (vals, stride, len)) in tables.iter().enumerate() {
            let i = (idx / stride) % len;
            if slot == 2 && !s.model.base().spiral {
                continue;
            }
            prop_assert_eq!(vals[i], v[slot], "slot {} of case {}", slot, idx);
        }
    }

    #[test]
    fn mangled_scene_text_is_an_error_not_a_panic(cut in 0.0f64..1.0, at in 0.0f64..1.0, junk in "[\\[\\]=\"#a-z0-9.,{} \n-]{0,6}") {
        let good = include_str!("../sweeps/paper-valves.toml");
        let mut t: String = good.chars().take((good.chars().count() as f64 * cut) as usize).collect();
        let pos = t.char_indices().map(|(i, _)| i).nth((t.chars().count() as f64 * at) as usize).unwrap_or(t.len());
        t.insert_str(pos, &junk);
        if let Err(e) = parse_any(&t, "m.toml", "m") {
            prop_assert!(e.to_string().starts_with("m.toml"), "{}", e);
        }
        let free = include_str!("../sweeps/paper-free.toml");
        let mut f: String = free.chars().take((free.chars().count() as f64 * cut) as usize).collect();
        f.push_str(&junk);
        if let Err(e) = parse_any(&f, "f.toml", "f") {
            prop_assert!(e.to_string().starts_with("f.toml"), "{}", e);
        }
    }
}
