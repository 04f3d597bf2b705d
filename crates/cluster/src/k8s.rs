//! Kubernetes: a run as one `List` of manifests, written as JSON (which is
//! YAML, so `kubectl apply -f run.json` takes it).
//!
//! The list holds a ConfigMap with the experiment configuration, one Indexed
//! Job per phase that has units (the index is the worker's shard) and a merge
//! Job. Kubernetes Jobs cannot depend on one another, so all of them start
//! at once and the later ones wait instead: the evaluation workers run with
//! `--wait SECONDS` for the trainings' done markers in the shared run folder,
//! and the merge with `merge RUN --wait SECONDS` for every unit's. The
//! markers also make a retried index, an evicted pod or a re-applied Job
//! redo only the units that are not done.
//!
//! Every pod runs the image's `xtask` as the non-root user
//! [`RUN_AS`] (the Dockerfile's), meets the "restricted" Pod Security
//! Standard, mounts the ConfigMap read-only at [`CONFIG_DIR`] and the shared
//! ReadWriteMany claim at [`Spec::mount`].

use std::path::{Component, Path, PathBuf};

use serde_json::{Value, json};

use crate::{ClusterError, Grid, Phase, Worker};

/// A run on a Kubernetes cluster: everything in its manifests that varies.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Spec {
    /// The run's name: the run folder's name under [`Spec::mount`], the
    /// prefix of every object's `metadata.name` (`NAME-config`,
    /// `NAME-train`, `NAME-eval`, `NAME-merge`) and the
    /// `app.kubernetes.io/instance` label. An RFC 1123 label that starts
    /// with a letter, of at most [`MAX_NAME_LEN`] characters.
    pub name: String,
    /// The container image, with the `xtask` binary on its `PATH` (the
    /// workspace's Dockerfile builds one).
    pub image: String,
    /// The experiment configuration's text. It is shipped in an immutable
    /// ConfigMap (at most 1 MiB, the API server's limit) and mounted
    /// read-only as [`CONFIG_PATH`]: a run's units belong to one
    /// configuration, so another configuration is another run name.
    pub config_toml: String,
    /// The name of an existing ReadWriteMany PersistentVolumeClaim that
    /// holds the shared run folder, writable by [`RUN_AS`].
    pub claim: String,
    /// Where the claim is mounted in every pod (absolute); the run folder is
    /// `mount/name`.
    pub mount: PathBuf,
    /// The most indices of a phase's Indexed Job ([`Grid::shards`]: fewer
    /// when the phase has fewer units).
    pub shards: usize,
    /// Cores of each worker pod: its `--threads` and its CPU request and
    /// limit.
    pub threads: usize,
    /// Retries of each index, counted separately (`backoffLimitPerIndex`;
    /// the merge Job's `backoffLimit`). Evictions and pre-emptions are not
    /// counted. The API server refuses values above `i32::MAX`.
    pub backoff_limit_per_index: u32,
    /// How long an evaluation worker waits for the trainings its units
    /// need, and the merge for all units, in seconds.
    pub wait_seconds: u64,
}

/// The folder where the ConfigMap is mounted in every pod.
pub const CONFIG_DIR: &str = "/etc/pursuit";

/// The configuration file as every pod sees it (the workers' `--config`).
pub const CONFIG_PATH: &str = "/etc/pursuit/config.toml";

/// The ConfigMap's key, and the file's name in [`CONFIG_DIR`].
const CONFIG_KEY: &str = "config.toml";

/// The user and group id of every pod: the Dockerfile's numeric `USER`,
/// which the kubelet needs numeric to enforce `runAsNonRoot`.
pub const RUN_AS: i64 = 10001;

/// The longest run name: with the longest suffix (`-config`) an object's
/// name stays within the 63 characters that a Job's name may have (it
/// becomes a label value of its pods).
pub const MAX_NAME_LEN: usize = 63 - "-config".len();

/// The variable that holds an Indexed Job's index in its pods.
const INDEX_VAR: &str = "JOB_COMPLETION_INDEX";

/// The program every container runs, as its image's `PATH` finds it.
const PROGRAM: &str = "xtask";

/// The manifests of a run of `grid`: a `List` of the ConfigMap, the Indexed
/// Jobs of the phases that have units (trainings, then evaluations) and the
/// merge Job.
///
/// The workers' container arguments are [`Worker::args`] with the shard
/// `$(JOB_COMPLETION_INDEX)/N`, which the kubelet expands from the
/// variable the container declares, so no shell is involved.
pub fn manifests(spec: &Spec, grid: &Grid) -> Result<Value, ClusterError> {
    check(spec)?;
    let worker = Worker {
        program: PathBuf::from(PROGRAM),
        config: PathBuf::from(CONFIG_PATH),
        run_dir: spec.mount.join(&spec.name),
        threads: spec.threads,
    };
    let wait = vec!["--wait".to_owned(), spec.wait_seconds.to_string()];
    let mut items = vec![config_map(spec)];
    for phase in Phase::ALL {
        let shards = grid.shards(phase, spec.shards);
        if shards == 0 {
            continue;
        }
        let extra = match phase {
            Phase::Train => &[][..],
            Phase::Evaluate => &wait[..],
        };
        let args = worker.args(phase, &format!("$({INDEX_VAR})"), shards, extra);
        items.push(indexed_job(spec, phase, shards, args));
    }
    items.push(merge_job(spec, worker.merge_args(&wait)));
    Ok(json!({ "apiVersion": "v1", "kind": "List", "items": items }))
}

/// Refuses a spec whose manifests the API server or the pods would reject.
fn check(spec: &Spec) -> Result<(), ClusterError> {
    check_name(&spec.name)?;
    check_claim(&spec.claim)?;
    check_image(&spec.image)?;
    check_mount(&spec.mount)?;
    if spec.shards == 0 {
        return Err(ClusterError::Zero { what: "shards" });
    }
    if spec.threads == 0 {
        return Err(ClusterError::Zero { what: "threads" });
    }
    Ok(())
}

/// The run name: an RFC 1123 label that starts with a letter and leaves
/// room for the objects' suffixes.
fn check_name(name: &str) -> Result<(), ClusterError> {
    let fail = |why| {
        Err(ClusterError::Name {
            what: "run name",
            value: name.to_owned(),
            why,
        })
    };
    if name.is_empty() {
        return fail("is empty");
    }
    if name.len() > MAX_NAME_LEN {
        return fail("is longer than 56 characters (NAME-config must fit in 63)");
    }
    if !name.starts_with(|c: char| c.is_ascii_lowercase()) {
        return fail("must start with a lowercase letter");
    }
    if let Err(why) = check_label(name, "may hold only lowercase letters, digits and '-'") {
        return fail(why);
    }
    Ok(())
}

/// The claim's name: an RFC 1123 subdomain (the rule for the names of
/// PersistentVolumeClaims).
fn check_claim(claim: &str) -> Result<(), ClusterError> {
    let why = if claim.is_empty() {
        "is empty"
    } else if claim.len() > 253 {
        "is longer than 253 characters"
    } else {
        let chars = "may hold only lowercase letters, digits, '-' and '.'";
        match claim
            .split('.')
            .try_for_each(|label| check_label(label, chars))
        {
            Ok(()) => return Ok(()),
            Err(why) => why,
        }
    };
    Err(ClusterError::Name {
        what: "claim",
        value: claim.to_owned(),
        why,
    })
}

/// One dot-free piece of an RFC 1123 name; `chars` says which characters
/// the whole name may hold.
fn check_label(label: &str, chars: &'static str) -> Result<(), &'static str> {
    let alnum = |c: char| c.is_ascii_lowercase() || c.is_ascii_digit();
    if label.is_empty() {
        Err("has an empty part between dots")
    } else if label.len() > 63 {
        Err("has a part longer than 63 characters")
    } else if !label.chars().all(|c| alnum(c) || c == '-') {
        Err(chars)
    } else if !label.starts_with(alnum) || !label.ends_with(alnum) {
        Err("must start and end with a lowercase letter or a digit")
    } else {
        Ok(())
    }
}

/// The image reference: the API server refuses an empty one or one with
/// surrounding spaces, and a space inside cannot name an image.
fn check_image(image: &str) -> Result<(), ClusterError> {
    let why = if image.is_empty() {
        "is empty"
    } else if image.chars().any(char::is_whitespace) {
        "contains white space"
    } else {
        return Ok(());
    };
    Err(ClusterError::Name {
        what: "image",
        value: image.to_owned(),
        why,
    })
}

/// The claim's mount point: absolute, plain and clear of the ConfigMap's.
fn check_mount(mount: &Path) -> Result<(), ClusterError> {
    let why = if mount.to_str().is_none() {
        "is not valid UTF-8"
    } else if !mount.is_absolute() {
        "must be absolute (it is a mount point in the pods)"
    } else if mount.parent().is_none() {
        "is the root of the container's file system"
    } else if mount.components().any(|c| c == Component::ParentDir) {
        "must not contain '..'"
    } else if mount.starts_with(CONFIG_DIR) || Path::new(CONFIG_DIR).starts_with(mount) {
        "must neither contain nor lie in /etc/pursuit, the configuration's mount point"
    } else {
        return Ok(());
    };
    Err(ClusterError::Path {
        path: mount.to_owned(),
        why,
    })
}

/// The ConfigMap that holds the configuration.
fn config_map(spec: &Spec) -> Value {
    json!({
        "apiVersion": "v1",
        "kind": "ConfigMap",
        "metadata": metadata(spec, "config"),
        "immutable": true,
        "data": { CONFIG_KEY: spec.config_toml },
    })
}

/// The Indexed Job of `phase`, whose index `i` runs shard `i` of `shards`.
fn indexed_job(spec: &Spec, phase: Phase, shards: usize, args: Vec<String>) -> Value {
    // The index comes from the downward API, declared here (the Job
    // controller would add the same variable) so that `$(JOB_COMPLETION_INDEX)`
    // in `args` visibly refers to a variable of the container.
    let env = json!([{
        "name": INDEX_VAR,
        "valueFrom": { "fieldRef": {
            "fieldPath": "metadata.annotations['batch.kubernetes.io/job-completion-index']",
        } },
    }]);
    let mut template = pod_template(spec, phase.name(), spec.threads, args);
    template["spec"]["containers"][0]["env"] = env;
    // No `maxFailedIndexes`: an index that keeps failing should not stop the
    // others, whose finished units a rerun of the Job keeps.
    json!({
        "apiVersion": "batch/v1",
        "kind": "Job",
        "metadata": metadata(spec, phase.name()),
        "spec": {
            "completionMode": "Indexed",
            "completions": shards,
            "parallelism": shards,
            "backoffLimitPerIndex": spec.backoff_limit_per_index,
            "podFailurePolicy": pod_failure_policy(),
            "template": template,
        },
    })
}

/// The Job that merges the run once every unit is done.
fn merge_job(spec: &Spec, args: Vec<String>) -> Value {
    json!({
        "apiVersion": "batch/v1",
        "kind": "Job",
        "metadata": metadata(spec, "merge"),
        "spec": {
            "completions": 1,
            "parallelism": 1,
            "backoffLimit": spec.backoff_limit_per_index,
            "podFailurePolicy": pod_failure_policy(),
            "template": pod_template(spec, "merge", 1, args),
        },
    })
}

/// A pod that the cluster took away (eviction, pre-emption, a drained node)
/// did not fail: its retry is not counted against the backoff limit.
fn pod_failure_policy() -> Value {
    json!({ "rules": [{
        "action": "Ignore",
        "onPodConditions": [{ "type": "DisruptionTarget", "status": "True" }],
    }] })
}

/// The pod of `component`: one container running `xtask args` on `cpus`
/// cores, with the configuration and the run folder mounted.
fn pod_template(spec: &Spec, component: &str, cpus: usize, args: Vec<String>) -> Value {
    let cpus = cpus.to_string();
    json!({
        "metadata": { "labels": labels(spec, component) },
        "spec": {
            "restartPolicy": "Never",
            "securityContext": {
                "runAsNonRoot": true,
                "runAsUser": RUN_AS,
                "runAsGroup": RUN_AS,
                "fsGroup": RUN_AS,
                // Without it some volume drivers chown the whole run folder
                // at every mount.
                "fsGroupChangePolicy": "OnRootMismatch",
                "seccompProfile": { "type": "RuntimeDefault" },
            },
            "containers": [{
                "name": component,
                "image": spec.image,
                "command": [PROGRAM],
                "args": args,
                "resources": {
                    "requests": { "cpu": cpus },
                    "limits": { "cpu": cpus },
                },
                "securityContext": {
                    "allowPrivilegeEscalation": false,
                    "capabilities": { "drop": ["ALL"] },
                },
                "volumeMounts": [
                    { "name": "config", "mountPath": CONFIG_DIR, "readOnly": true },
                    { "name": "runs", "mountPath": spec.mount.display().to_string() },
                ],
            }],
            "volumes": [
                {
                    "name": "config",
                    "configMap": {
                        "name": object_name(spec, "config"),
                        "items": [{ "key": CONFIG_KEY, "path": CONFIG_KEY }],
                    },
                },
                { "name": "runs", "persistentVolumeClaim": { "claimName": spec.claim } },
            ],
        },
    })
}

/// The metadata of the run's object for `component`.
fn metadata(spec: &Spec, component: &str) -> Value {
    json!({ "name": object_name(spec, component), "labels": labels(spec, component) })
}

/// `NAME-component`.
fn object_name(spec: &Spec, component: &str) -> String {
    format!("{}-{component}", spec.name)
}

/// The recommended labels: which program, which run, which part of it
/// (`config`, `train`, `eval` or `merge`).
fn labels(spec: &Spec, component: &str) -> Value {
    json!({
        "app.kubernetes.io/name": "pursuit",
        "app.kubernetes.io/instance": spec.name,
        "app.kubernetes.io/component": component,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> Spec {
        Spec {
            name: "smoke".to_owned(),
            image: "registry.example/pursuit:1".to_owned(),
            config_toml: "name = \"smoke\"\n".to_owned(),
            claim: "pursuit-runs".to_owned(),
            mount: PathBuf::from("/runs"),
            shards: 4,
            threads: 2,
            backoff_limit_per_index: 3,
            wait_seconds: 600,
        }
    }

    /// The error of the spec that `edit` makes, as its message, or "ok".
    fn check(edit: impl FnOnce(&mut Spec), expected: &str) {
        let mut spec = spec();
        edit(&mut spec);
        let grid = Grid {
            trainings: 2,
            evaluations: 5,
        };
        let actual = match manifests(&spec, &grid) {
            Ok(_) => "ok".to_owned(),
            Err(error) => error.to_string(),
        };
        assert_eq!(actual, expected);
    }

    #[test]
    fn names_are_rfc_1123_labels_that_start_with_a_letter() {
        check(|s| s.name = "run-2024-a".to_owned(), "ok");
        check(|s| s.name = "a".repeat(MAX_NAME_LEN), "ok");
        check(|s| s.name = String::new(), "run name \"\" is empty");
        check(
            |s| s.name = "a".repeat(MAX_NAME_LEN + 1),
            &format!(
                "run name \"{}\" is longer than 56 characters (NAME-config must fit in 63)",
                "a".repeat(MAX_NAME_LEN + 1)
            ),
        );
        check(
            |s| s.name = "2024-run".to_owned(),
            "run name \"2024-run\" must start with a lowercase letter",
        );
        check(
            |s| s.name = "Smoke".to_owned(),
            "run name \"Smoke\" must start with a lowercase letter",
        );
        check(
            |s| s.name = "smoke_1".to_owned(),
            "run name \"smoke_1\" may hold only lowercase letters, digits and '-'",
        );
        check(
            |s| s.name = "smoke.1".to_owned(),
            "run name \"smoke.1\" may hold only lowercase letters, digits and '-'",
        );
        check(
            |s| s.name = "smoke-".to_owned(),
            "run name \"smoke-\" must start and end with a lowercase letter or a digit",
        );
    }

    #[test]
    fn the_length_limit_leaves_room_for_every_suffix() {
        assert_eq!(MAX_NAME_LEN, 56, "update the message of check_name");
        let longest = ["config", "train", "eval", "merge"]
            .map(str::len)
            .into_iter()
            .max();
        assert_eq!(MAX_NAME_LEN + 1 + longest.unwrap(), 63);
    }

    #[test]
    fn claims_are_rfc_1123_subdomains() {
        check(|s| s.claim = "nfs.runs-1".to_owned(), "ok");
        check(|s| s.claim = String::new(), "claim \"\" is empty");
        check(
            |s| s.claim = "runs..nfs".to_owned(),
            "claim \"runs..nfs\" has an empty part between dots",
        );
        check(
            |s| s.claim = "Runs".to_owned(),
            "claim \"Runs\" may hold only lowercase letters, digits, '-' and '.'",
        );
        check(
            |s| s.claim = "-runs".to_owned(),
            "claim \"-runs\" must start and end with a lowercase letter or a digit",
        );
    }

    #[test]
    fn images_mounts_and_counts_are_checked() {
        check(|s| s.image = String::new(), "image \"\" is empty");
        check(
            |s| s.image = "pursuit :1".to_owned(),
            "image \"pursuit :1\" contains white space",
        );
        check(
            |s| s.mount = PathBuf::from("runs"),
            "path runs must be absolute (it is a mount point in the pods)",
        );
        check(
            |s| s.mount = PathBuf::from("/"),
            "path / is the root of the container's file system",
        );
        check(
            |s| s.mount = PathBuf::from("/runs/../etc"),
            "path /runs/../etc must not contain '..'",
        );
        for mount in ["/etc", "/etc/pursuit", "/etc/pursuit/runs"] {
            check(
                |s| s.mount = PathBuf::from(mount),
                &format!(
                    "path {mount} must neither contain nor lie in /etc/pursuit, \
                     the configuration's mount point"
                ),
            );
        }
        check(|s| s.mount = PathBuf::from("/etc/pursuit-runs"), "ok");
        check(|s| s.shards = 0, "shards must be at least 1");
        check(|s| s.threads = 0, "threads must be at least 1");
        check(|s| s.wait_seconds = 0, "ok");
        check(|s| s.backoff_limit_per_index = 0, "ok");
    }

    #[test]
    fn the_config_path_is_the_mounted_key() {
        assert_eq!(
            Path::new(CONFIG_DIR).join(CONFIG_KEY),
            Path::new(CONFIG_PATH)
        );
    }
}
