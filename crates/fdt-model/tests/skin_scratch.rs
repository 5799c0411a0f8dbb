mod common;
use fdt_model::metrics;
use fdt_table::Evaluator;

#[test]
fn scratch() {
    let c = common::mediapipe_compiled();
    let ctx = common::mediapipe_ctx();
    let ev = Evaluator::new(&c.tables);
    for cov in &c.coverage {
        println!(
            "FAP {:2} {:?} {} {}",
            cov.fap, cov.kind, cov.implemented, cov.reason
        );
    }
    for n in &c.notes {
        println!("note {:?}: {}", n.fap, n.message);
    }
    let model = common::mediapipe();
    for (n, e) in &model.fap_table.faps {
        if let Some(a) = metrics::fp_accuracy(&ctx, &ev, *n, e) {
            if c.coverage.iter().any(|x| x.fap == *n && x.implemented) {
                println!("acc {n}: {a:?}");
            }
        }
    }
}
