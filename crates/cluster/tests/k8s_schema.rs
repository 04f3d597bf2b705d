//! The Kubernetes manifests against the official JSON schemas of their kinds
//! (Kubernetes 1.33, strict: no field that the API does not define), shipped
//! in `schemas/` so that the tests need no network; and the validator
//! against manifests broken on purpose, so that a passing test means
//! something.

use std::path::PathBuf;
use std::sync::OnceLock;

use jsonschema::{Registry, Validator};
use pursuit_cluster::k8s::{self, Spec};
use pursuit_cluster::{ClusterError, Grid};
use serde_json::{Value, json};

/// Where the per-kind schemas' `$ref`s point (their `$id`s are
/// `https://kubernetes.io/api/<kind>/...`).
const DEFINITIONS_URI: &str = "https://kubernetes.io/api/_definitions.json";

struct Schemas {
    job: Validator,
    config_map: Validator,
}

fn schemas() -> &'static Schemas {
    static SCHEMAS: OnceLock<Schemas> = OnceLock::new();
    SCHEMAS.get_or_init(|| {
        let parse = |text: &str| -> Value { serde_json::from_str(text).expect("a shipped schema") };
        let definitions = parse(include_str!(
            "../schemas/v1.33.0-local-strict/_definitions.json"
        ));
        let registry = Registry::new()
            .add(DEFINITIONS_URI, definitions)
            .expect("the definitions register")
            .prepare()
            .expect("the definitions resolve");
        // Offline: a `$ref` that the shipped files do not hold fails here
        // instead of being fetched.
        let build = |text: &str| {
            jsonschema::options()
                .offline()
                .with_registry(&registry)
                .build(&parse(text))
                .expect("the schema compiles with every reference resolved")
        };
        Schemas {
            job: build(include_str!(
                "../schemas/v1.33.0-local-strict/job-batch-v1.json"
            )),
            config_map: build(include_str!(
                "../schemas/v1.33.0-local-strict/configmap-v1.json"
            )),
        }
    })
}

/// The schema errors of one manifest, as `path: message` lines.
fn errors(item: &Value) -> Vec<String> {
    let schema = match item["kind"].as_str() {
        Some("Job") => &schemas().job,
        Some("ConfigMap") => &schemas().config_map,
        kind => panic!("no schema for kind {kind:?}"),
    };
    errors_against(schema, item)
}

fn errors_against(schema: &Validator, item: &Value) -> Vec<String> {
    schema
        .iter_errors(item)
        .map(|error| format!("{}: {error}", error.instance_path()))
        .collect()
}

fn spec() -> Spec {
    Spec {
        name: "smoke".to_owned(),
        image: "registry.example/pursuit:0.1.0".to_owned(),
        config_toml: "[experiment]\nname = \"smoke\"\n".to_owned(),
        claim: "pursuit-runs".to_owned(),
        mount: PathBuf::from("/runs"),
        shards: 4,
        threads: 8,
        backoff_limit_per_index: 2,
        wait_seconds: 3600,
    }
}

fn grid(trainings: usize, evaluations: usize) -> Grid {
    Grid {
        trainings,
        evaluations,
    }
}

fn items(spec: &Spec, grid: &Grid) -> Vec<Value> {
    let list = k8s::manifests(spec, grid).expect("a valid spec");
    assert_eq!(list["apiVersion"], "v1");
    assert_eq!(list["kind"], "List");
    list["items"].as_array().expect("a list's items").clone()
}

fn item<'a>(items: &'a [Value], name: &str) -> &'a Value {
    items
        .iter()
        .find(|item| item["metadata"]["name"] == name)
        .unwrap_or_else(|| panic!("no item {name}"))
}

fn strings(value: &Value) -> Vec<&str> {
    let array = value
        .as_array()
        .unwrap_or_else(|| panic!("{value} is no array"));
    array
        .iter()
        .map(|v| v.as_str().expect("a string"))
        .collect()
}

/// `item` with the value at `pointer` edited: broken on purpose.
fn broken(item: &Value, pointer: &str, edit: impl FnOnce(&mut Value)) -> Value {
    let mut item = item.clone();
    edit(
        item.pointer_mut(pointer)
            .unwrap_or_else(|| panic!("no {pointer}")),
    );
    item
}

/// Renames the field `from` of an object to `to`.
fn rename(from: &'static str, to: &'static str) -> impl FnOnce(&mut Value) {
    move |object| {
        let object = object.as_object_mut().expect("an object");
        let value = object
            .remove(from)
            .unwrap_or_else(|| panic!("no field {from}"));
        object.insert(to.to_owned(), value);
    }
}

#[test]
fn every_item_validates_against_the_strict_schema_of_its_kind() {
    let cases = [
        (spec(), grid(12, 30)),
        (spec(), grid(0, 3)),
        (spec(), grid(1, 1)),
    ];
    let long = Spec {
        name: "a".repeat(k8s::MAX_NAME_LEN),
        claim: "nfs.shared-runs".to_owned(),
        mount: PathBuf::from("/mnt/shared/runs"),
        shards: 1000,
        threads: 64,
        backoff_limit_per_index: 0,
        wait_seconds: 0,
        ..spec()
    };
    for (spec, grid) in cases.into_iter().chain([(long, grid(5000, 20000))]) {
        for item in items(&spec, &grid) {
            let errors = errors(&item);
            assert!(
                errors.is_empty(),
                "{}: {errors:#?}",
                item["metadata"]["name"]
            );
        }
    }
}

#[test]
fn the_list_holds_the_config_the_phases_with_units_and_the_merge() {
    let check = |grid: Grid, expected: &[(&str, &str)]| {
        let items = items(&spec(), &grid);
        let actual: Vec<(&str, &str)> = items
            .iter()
            .map(|item| {
                let kind = item["kind"].as_str().unwrap();
                (kind, item["metadata"]["name"].as_str().unwrap())
            })
            .collect();
        assert_eq!(actual, expected, "{grid:?}");
    };
    check(
        grid(12, 30),
        &[
            ("ConfigMap", "smoke-config"),
            ("Job", "smoke-train"),
            ("Job", "smoke-eval"),
            ("Job", "smoke-merge"),
        ],
    );
    check(
        grid(0, 30),
        &[
            ("ConfigMap", "smoke-config"),
            ("Job", "smoke-eval"),
            ("Job", "smoke-merge"),
        ],
    );
    check(
        grid(12, 0),
        &[
            ("ConfigMap", "smoke-config"),
            ("Job", "smoke-train"),
            ("Job", "smoke-merge"),
        ],
    );
}

#[test]
fn indexed_jobs_take_their_shard_from_the_completion_index() {
    // (trainings, evaluations, shards): the phases' index counts.
    let check = |(trainings, evaluations): (usize, usize), expected: (usize, usize)| {
        let items = items(&spec(), &grid(trainings, evaluations));
        for (name, units, extra, shards) in [
            ("smoke-train", "train", &[][..], expected.0),
            (
                "smoke-eval",
                "eval,exact",
                &["--wait", "3600"][..],
                expected.1,
            ),
        ] {
            let job = item(&items, name);
            let spec = &job["spec"];
            // The schema takes any string here (see
            // `the_schema_does_not_enumerate_completion_modes`).
            assert_eq!(spec["completionMode"], "Indexed");
            assert_eq!(spec["completions"], shards);
            assert_eq!(spec["parallelism"], shards);
            assert_eq!(spec["backoffLimitPerIndex"], 2);
            let pod = &spec["template"]["spec"];
            assert_eq!(pod["restartPolicy"], "Never");
            let container = &pod["containers"][0];
            assert_eq!(strings(&container["command"]), ["xtask"]);
            let shard = format!("$(JOB_COMPLETION_INDEX)/{shards}");
            let mut args = vec![
                "experiments",
                "--config",
                "/etc/pursuit/config.toml",
                "--out",
                "/runs/smoke",
                "--shard",
                &shard,
                "--units",
                units,
                "--threads",
                "8",
            ];
            args.extend_from_slice(extra);
            assert_eq!(strings(&container["args"]), args, "{name}");
            assert_eq!(
                container["env"],
                json!([{
                    "name": "JOB_COMPLETION_INDEX",
                    "valueFrom": { "fieldRef": {
                        "fieldPath": "metadata.annotations['batch.kubernetes.io/job-completion-index']",
                    } },
                }])
            );
            let cpus = json!({ "cpu": "8" });
            assert_eq!(
                container["resources"],
                json!({ "requests": cpus, "limits": cpus })
            );
        }
    };
    check((12, 30), (4, 4));
    check((3, 30), (3, 4));
    check((1, 2), (1, 2));
}

#[test]
fn the_merge_job_runs_once_and_waits_for_every_unit() {
    let items = items(&spec(), &grid(12, 30));
    let job = item(&items, "smoke-merge");
    assert_eq!(job["spec"]["completions"], 1);
    assert_eq!(job["spec"]["parallelism"], 1);
    assert_eq!(job["spec"].get("completionMode"), None);
    let pod = &job["spec"]["template"]["spec"];
    assert_eq!(pod["restartPolicy"], "Never");
    let container = &pod["containers"][0];
    assert_eq!(strings(&container["command"]), ["xtask"]);
    assert_eq!(
        strings(&container["args"]),
        ["merge", "/runs/smoke", "--wait", "3600"]
    );
    assert_eq!(container.get("env"), None, "the merge has no index");
}

#[test]
fn every_pod_mounts_the_config_read_only_and_the_claim() {
    let spec = spec();
    let items = items(&spec, &grid(12, 30));
    let config = item(&items, "smoke-config");
    assert_eq!(config["data"], json!({ "config.toml": spec.config_toml }));
    for name in ["smoke-train", "smoke-eval", "smoke-merge"] {
        let pod = &item(&items, name)["spec"]["template"]["spec"];
        assert_eq!(
            pod["containers"][0]["volumeMounts"],
            json!([
                { "name": "config", "mountPath": "/etc/pursuit", "readOnly": true },
                { "name": "runs", "mountPath": "/runs" },
            ]),
            "{name}"
        );
        assert_eq!(pod["volumes"][0]["configMap"]["name"], "smoke-config");
        assert_eq!(
            pod["volumes"][1]["persistentVolumeClaim"]["claimName"],
            "pursuit-runs"
        );
        assert_eq!(pod["securityContext"]["runAsNonRoot"], true);
        assert_eq!(pod["securityContext"]["runAsUser"], k8s::RUN_AS);
    }
}

#[test]
fn objects_and_pods_carry_the_run_and_component_labels() {
    let items = items(&spec(), &grid(12, 30));
    for (name, component) in [
        ("smoke-config", "config"),
        ("smoke-train", "train"),
        ("smoke-eval", "eval"),
        ("smoke-merge", "merge"),
    ] {
        let item = item(&items, name);
        let labels = json!({
            "app.kubernetes.io/name": "pursuit",
            "app.kubernetes.io/instance": "smoke",
            "app.kubernetes.io/component": component,
        });
        assert_eq!(item["metadata"]["labels"], labels, "{name}");
        if item["kind"] == "Job" {
            assert_eq!(
                item["spec"]["template"]["metadata"]["labels"], labels,
                "{name}"
            );
        }
    }
}

#[test]
fn the_validator_rejects_manifests_broken_on_purpose() {
    let items = items(&spec(), &grid(12, 30));
    let job = item(&items, "smoke-train");
    let config = item(&items, "smoke-config");
    let container = "/spec/template/spec/containers/0";
    // (broken item, where the one error is, what it names)
    let jobs = [
        (
            broken(job, "/spec", rename("completionMode", "completionMod")),
            "/spec",
            "completionMod",
        ),
        (
            broken(
                job,
                "/spec",
                rename("backoffLimitPerIndex", "backoffLimitPerIndexes"),
            ),
            "/spec",
            "backoffLimitPerIndexes",
        ),
        (
            broken(job, container, rename("args", "arg")),
            container,
            "'arg'",
        ),
        (
            broken(
                job,
                &format!("{container}/env/0/valueFrom"),
                rename("fieldRef", "fieldref"),
            ),
            "/spec/template/spec/containers/0/env/0/valueFrom",
            "fieldref",
        ),
        (
            broken(
                job,
                "/spec/template/spec/securityContext/seccompProfile",
                |p| {
                    p["profile"] = json!("RuntimeDefault");
                },
            ),
            "/spec/template/spec/securityContext/seccompProfile",
            "profile",
        ),
        (
            broken(job, "/spec/completions", |n| *n = json!("4")),
            "/spec/completions",
            "\"4\"",
        ),
        (
            broken(job, "/kind", |kind| *kind = json!("Jobs")),
            "/kind",
            "Jobs",
        ),
        (
            broken(job, "/apiVersion", |version| {
                *version = json!("batch/v1beta1")
            }),
            "/apiVersion",
            "batch/v1beta1",
        ),
    ];
    let configs = [
        (broken(config, "", rename("data", "datas")), "", "datas"),
        (
            broken(config, "/data/config.toml", |text| *text = json!(1)),
            "/data/config.toml",
            "1",
        ),
    ];
    let cases = (jobs.iter().map(|case| (&schemas().job, case)))
        .chain(configs.iter().map(|case| (&schemas().config_map, case)));
    for (schema, (item, path, needle)) in cases {
        let errors = errors_against(schema, item);
        assert!(
            matches!(&errors[..], [error] if error.starts_with(&format!("{path}: ")) && error.contains(needle)),
            "{path} {needle}: {errors:?}"
        );
    }
}

/// The schema leaves `completionMode` a free string (the API server checks
/// it), so a test of the manifests must assert the value itself.
#[test]
fn the_schema_does_not_enumerate_completion_modes() {
    let items = items(&spec(), &grid(12, 30));
    let job = broken(
        item(&items, "smoke-train"),
        "/spec/completionMode",
        |mode| {
            *mode = json!("indexed");
        },
    );
    assert_eq!(errors(&job), Vec::<String>::new());
}

#[test]
fn the_shipped_schemas_know_backoff_limit_per_index() {
    let definitions: Value = serde_json::from_str(include_str!(
        "../schemas/v1.33.0-local-strict/_definitions.json"
    ))
    .unwrap();
    assert_eq!(definitions["$id"], DEFINITIONS_URI);
    let job_spec = &definitions["$defs"]["io.k8s.api.batch.v1.JobSpec"];
    assert_eq!(job_spec["additionalProperties"], false);
    assert!(job_spec["properties"]["backoffLimitPerIndex"].is_object());
}

#[test]
fn invalid_specs_are_refused_before_any_manifest() {
    let grid = grid(12, 30);
    let name = |name: &str| {
        k8s::manifests(
            &Spec {
                name: name.to_owned(),
                ..spec()
            },
            &grid,
        )
    };
    for bad in [
        "",
        "Smoke",
        "1smoke",
        "smoke_run",
        "smoke.run",
        "smoke-",
        &"a".repeat(57),
    ] {
        let error = name(bad).expect_err(bad);
        assert!(
            matches!(&error, ClusterError::Name { what: "run name", value, .. } if value == bad),
            "{bad}: {error}"
        );
    }
    let claim = k8s::manifests(
        &Spec {
            claim: "Runs".to_owned(),
            ..spec()
        },
        &grid,
    );
    assert!(matches!(
        claim,
        Err(ClusterError::Name { what: "claim", .. })
    ));
    let mount = k8s::manifests(
        &Spec {
            mount: PathBuf::from("runs"),
            ..spec()
        },
        &grid,
    );
    assert!(matches!(mount, Err(ClusterError::Path { .. })));
    let threads = k8s::manifests(
        &Spec {
            threads: 0,
            ..spec()
        },
        &grid,
    );
    assert!(matches!(
        threads,
        Err(ClusterError::Zero { what: "threads" })
    ));
}
