//! End to end through the CLI: `gpsym synth` → `gpsym train` → `gpsym eval` / `gpsym predict`,
//! on a T-LESS model from ../shared. Needs the `train` feature.

use crate::common;

use std::path::Path;
use std::process::Command;

fn gpsym(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gpsym"))
        .args(args)
        .output()
        .expect("gpsym runs")
}

fn ok(args: &[&str]) -> String {
    let out = gpsym(args);
    assert!(
        out.status.success(),
        "gpsym {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The arguments of `gpsym train` on obj 5 of `data` with the small network of these tests
/// (width ×0.125, 64 px, batch 4, seed 1, no augmentation, a log line every 10 steps), then
/// `extra`.
fn small_args<'a>(
    data: &'a str,
    models: &'a str,
    loss: &'a str,
    steps: &'a str,
    out: &'a str,
    extra: &[&'a str],
) -> Vec<&'a str> {
    let mut args = vec![
        "train",
        "--data",
        data,
        "--models",
        models,
        "--objects",
        "5",
        "--loss",
        loss,
        "--steps",
        steps,
        "--batch-size",
        "4",
        "--width-mult",
        "0.125",
        "--resolution",
        "64",
        "--seed",
        "1",
        "--no-augment",
        "--log-every",
        "10",
        "--out",
        out,
    ];
    args.extend_from_slice(extra);
    args
}

/// `gpsym train` with [`small_args`], which must succeed.
fn train_small(data: &str, models: &str, loss: &str, steps: &str, out: &str, extra: &[&str]) {
    ok(&small_args(data, models, loss, steps, out, extra));
}

fn losses(run: &Path) -> Vec<(usize, f64)> {
    let text = std::fs::read_to_string(run.join("metrics.jsonl")).expect("metrics.jsonl");
    text.lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("a JSON line");
            (
                v["step"].as_u64().expect("step") as usize,
                v["loss"].as_f64().expect("loss"),
            )
        })
        .collect()
}

/// `gpsym synth` of the crops these tests train on (4 images of T-LESS obj 5, seed 1) into
/// `tmp`/data; returns the models folder and the data folder. Each test makes its own, so that
/// the three training runs below run side by side.
fn synth_obj5(tmp: &Path) -> (String, String) {
    let models = common::tless_models();
    let models = models.to_str().expect("utf-8 path").to_owned();
    let data = tmp.join("data").to_str().expect("utf-8 path").to_owned();
    // T-LESS obj 5: category 2 (a 2-fold axis), so the loss is MGPD.
    ok(&[
        "synth",
        "--models",
        &models,
        "--objects",
        "5",
        "--images",
        "4",
        "--seed",
        "1",
        "--out",
        &data,
    ]);
    (models, data)
}

#[test]
fn a_small_xyznet_overfits_a_handful_of_synthetic_crops_then_evaluates_and_resumes() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let (models, data) = synth_obj5(tmp.path());
    let (models, data_s) = (models.as_str(), data.as_str());
    let run = tmp.path().join("run");
    let run_s = run.to_str().unwrap();
    train_small(
        data_s,
        models,
        "amgpd",
        "300",
        run_s,
        &["--checkpoint-every", "50"],
    );
    let l = losses(&run);
    assert_eq!(l.last().map(|x| x.0), Some(300));
    let first = l[0].1;
    let last = l.last().unwrap().1;
    assert!(
        last * 10.0 <= first,
        "the loss fell only from {first} to {last} (need 10×): {l:?}"
    );

    let report: serde_json::Value = serde_json::from_str(&ok(&[
        "eval", "--run", run_s, "--data", data_s, "--json", "-",
    ]))
    .expect("eval JSON");
    for key in ["adds_auc", "add_or_adds_auc", "amgpd_auc", "gsd_auc"] {
        let v = report[key].as_f64().unwrap_or(-1.0);
        assert!((0.0..=100.0).contains(&v), "{key} = {v}");
    }
    assert_eq!(report["per_object"][0]["obj_id"], 5);
    assert_eq!(report["samples"], report["per_object"][0]["samples"]);
    // Overfitted on exactly these crops: the training crops themselves are recovered well.
    assert!(report["amgpd_auc"].as_f64().unwrap() > 50.0, "{report}");

    let pred: serde_json::Value = serde_json::from_str(&ok(&[
        "predict", "--run", run_s, "--data", data_s, "--image", "0",
    ]))
    .expect("predict JSON");
    assert_eq!(pred["prediction"]["obj_id"], 5);

    // Resume: 20 more steps continue the log from step 300.
    train_small(data_s, models, "amgpd", "320", run_s, &["--resume"]);
    let l2 = losses(&run);
    assert_eq!(&l2[..l.len()], &l[..]);
    assert_eq!(
        l2.iter().map(|x| x.0).collect::<Vec<_>>().last(),
        Some(&320)
    );
    assert_eq!(l2[l.len()].0, 310);

    // A run made without certificates cannot be resumed as certified.
    let out = gpsym(&small_args(
        data_s,
        models,
        "certified",
        "330",
        run_s,
        &["--resume"],
    ));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("without its loss certificate"),
        "{err}"
    );
}

/// The GSD loss end to end on the same crops: it trains and its run evaluates with GSD.
#[test]
fn a_small_xyznet_trains_with_the_gsd_loss_and_evaluates_its_auc() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let (models, data) = synth_obj5(tmp.path());
    let (models, data_s) = (models.as_str(), data.as_str());
    let run_gsd = tmp.path().join("run_gsd");
    let run_gsd_s = run_gsd.to_str().unwrap();
    train_small(data_s, models, "gsd", "120", run_gsd_s, &[]);
    let g = losses(&run_gsd);
    let (first, last) = (g[0].1, g.last().unwrap().1);
    assert!(
        last * 3.0 <= first,
        "the GSD loss fell only from {first} to {last} (need 3×): {g:?}"
    );
    let report: serde_json::Value = serde_json::from_str(&ok(&[
        "eval", "--run", run_gsd_s, "--data", data_s, "--json", "-",
    ]))
    .expect("eval JSON");
    let gsd_auc = report["gsd_auc"].as_f64().unwrap_or(-1.0);
    assert!((0.0..=100.0).contains(&gsd_auc), "gsd_auc = {gsd_auc}");
}

/// The certified loss: each object is certified as it is analysed, the certificate is kept with
/// the run (obj 5: its own MGPD has only correct minima), and it trains end to end.
#[test]
fn a_small_xyznet_trains_with_the_certified_loss_and_keeps_the_certificate() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let (models, data) = synth_obj5(tmp.path());
    let (models, data_s) = (models.as_str(), data.as_str());
    let run_cert = tmp.path().join("run_certified");
    let run_cert_s = run_cert.to_str().unwrap();
    train_small(
        data_s,
        models,
        "certified",
        "20",
        run_cert_s,
        &["--certify-samples", "20000"],
    );
    let objects: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(run_cert.join("objects.json")).expect("objects.json"),
    )
    .expect("objects JSON");
    let certificate = &objects["objects"][0]["certificate"];
    assert_eq!(certificate["metric"], "MGPD", "{certificate}");
    assert_eq!(certificate["valid"], true, "{certificate}");
    assert_eq!(certificate["samples"], 20000, "{certificate}");
    assert_eq!(losses(&run_cert).last().map(|x| x.0), Some(20));
}

#[test]
fn a_diverging_run_stops_with_a_clear_message() {
    let models = common::tless_models();
    let models = models.to_str().expect("utf-8 path");
    let tmp = tempfile::tempdir().expect("temp dir");
    let data = tmp.path().join("data");
    let (data_s, run_s) = (data.to_str().unwrap(), tmp.path().join("run"));
    ok(&[
        "synth",
        "--models",
        models,
        "--objects",
        "5",
        "--images",
        "2",
        "--seed",
        "2",
        "--out",
        data_s,
    ]);
    let out = gpsym(&[
        "train",
        "--data",
        data_s,
        "--models",
        models,
        "--loss",
        "adds",
        "--steps",
        "50",
        "--batch-size",
        "2",
        "--width-mult",
        "0.125",
        "--resolution",
        "64",
        "--lr",
        "1e30",
        "--out",
        run_s.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("stopped instead of training on garbage"),
        "{err}"
    );
}

#[test]
fn model_info_reports_the_reference_parameter_count() {
    let v: serde_json::Value =
        serde_json::from_str(&ok(&["model-info", "--classes", "30", "--json", "-"])).expect("JSON");
    assert_eq!(v["parameters"], 18_606_448);
}
