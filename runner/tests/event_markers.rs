//! The report marks events where `dipc_plan::markers` says they fall; the master applies them
//! where its [`EventSchedule`] says. The two read the same grid rule, and this test holds them
//! to the same points, in the same order, for every example plan (with the DSL's
//! modelDescription fixtures, so no FMU needs to be built).

mod common;

use common::{example_scripts, fixture_options};

use dipc_runner::stimuli::EventSchedule;

#[test]
fn the_report_marks_every_event_the_master_applies_at_its_point() {
    let options = fixture_options();
    let files = example_scripts();
    let mut marked = 0;
    for f in &files {
        let Ok(plan) = dipc_dsl::compile_file(f, &options) else {
            continue; // include-only fragments
        };
        let sim = &plan.simulation;
        let n = plan.step_count();
        let schedule = EventSchedule::on(&plan.events, sim).unwrap();
        let applied: Vec<(u64, usize)> = schedule
            .entries()
            .iter()
            .filter(|s| s.step < n)
            .map(|s| (s.step, s.event_index))
            .collect();
        let markers = dipc_plan::markers::event_markers(&plan);
        assert_eq!(markers.len(), applied.len(), "{}", f.display());
        for ((t, text), (k, i)) in markers.iter().zip(&applied) {
            assert_eq!(t.to_bits(), sim.point(*k).to_bits(), "{}", f.display());
            let target = plan.events[*i].target.to_string();
            assert!(
                text.starts_with(&target),
                "{}: {text} for {target}",
                f.display()
            );
        }
        marked += markers.len();
    }
    // paper_ideal alone disturbs the cart twice per run (40 s, 80 s).
    assert!(marked >= 2, "no example has events: {marked}");
}
