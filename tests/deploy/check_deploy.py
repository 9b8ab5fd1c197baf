#!/usr/bin/python3
"""Static checks of the deployment files against the server contract.

  check_deploy.py SOURCE_DIR CHECK [ARGS...]

CHECK is one of: dockerfile [DOCKERFILE], kubernetes, compose, promql, conventions,
live METRICS_FILE, runtime-packages BINARY... Prints one line per problem
and exits 1 if any.
The contract (flags, ports, paths, metrics) is tests/deploy/contract.json.
Run by tests/deploy/*_test.cc; no Docker engine or cluster is needed.
"""

import json
import os
import posixpath
import re
import shlex
import subprocess
import sys
import tempfile

import yaml

SOURCE = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else "."
CONTRACT = json.load(open(os.path.join(SOURCE, "tests/deploy/contract.json")))
FLAGS = set(CONTRACT["flags"]) | set(CONTRACT["extra_flags"])
# Flags the image's entry point sets: a config file or env value for them
# would be silently overridden (flags win), so deployments must not set them.
FIXED = {a[2:] for a in CONTRACT["entrypoint"] if a.startswith("--")}
GRPC_PORT = CONTRACT["grpc_port"]
METRICS_PORT = CONTRACT["metrics_port"]
PATHS = CONTRACT["http_paths"]
UID = CONTRACT["user"]["uid"]
METRICS = CONTRACT["metrics"]

problems = []


def fail(message):
    problems.append(message)


def expect(condition, message):
    if not condition:
        fail(message)
    return condition


def path(*parts):
    return os.path.join(SOURCE, *parts)


def load_yaml_all(file):
    with open(file) as f:
        return [d for d in yaml.safe_load_all(f) if d is not None]


# ---------------------------------------------------------------- packages
PACKAGE_NAME = re.compile(r"^[a-z0-9][a-z0-9+.-]+$")


def package_list():
    """scripts/packages.txt as the developers' guide defines it."""
    names = []
    for number, line in enumerate(open(path("scripts/packages.txt")), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        expect(PACKAGE_NAME.match(line),
               f"scripts/packages.txt:{number}: '{line}' is not one package name")
        names.append(line)
    return names


def run_filter(command, file):
    """Runs a shell filter (e.g. the Dockerfile's grep) on FILE."""
    out = subprocess.run(["/bin/bash", "-c", f"{command} {shlex.quote(file)}"],
                         capture_output=True, text=True)
    return out.stdout.split()


# -------------------------------------------------------------- dockerfile
def dockerfile_instructions(file):
    """[(stage_name, INSTRUCTION, arguments)] with continuations joined."""
    text = open(file).read()
    logical, current = [], ""
    for line in text.splitlines():
        if not current and (line.lstrip().startswith("#") or not line.strip()):
            continue
        if line.lstrip().startswith("#"):
            continue  # comment inside a continued instruction
        if line.endswith("\\"):
            current += line[:-1] + " "
        else:
            logical.append(current + line)
            current = ""
    result, stage = [], None
    for entry in logical:
        keyword, _, rest = entry.strip().partition(" ")
        keyword = keyword.upper()
        if keyword == "FROM":
            match = re.search(r"\bAS\s+(\S+)", rest, re.I)
            stage = match.group(1) if match else rest
        result.append((stage, keyword, rest.strip()))
    return result


def exec_form(rest, what):
    try:
        value = json.loads(rest)
        if isinstance(value, list):
            return value
    except json.JSONDecodeError:
        pass
    fail(f"Dockerfile: {what} must use the JSON (exec) form, got: {rest}")
    return []


def dockerignore_regex(pattern):
    """A .dockerignore pattern as a regex: ** spans folders, * and ? do not."""
    regex, i = "", 0
    while i < len(pattern):
        if pattern.startswith("**/", i):
            regex, i = regex + "(.*/)?", i + 3
        elif pattern.startswith("**", i):
            regex, i = regex + ".*", i + 2
        elif pattern[i] == "*":
            regex, i = regex + "[^/]*", i + 1
        elif pattern[i] == "?":
            regex, i = regex + "[^/]", i + 1
        else:
            regex, i = regex + re.escape(pattern[i]), i + 1
    return re.compile(regex + r"\Z")


def dockerignore_excludes(relative):
    """True if .dockerignore keeps RELATIVE (a path in the repo) out; a
    pattern that matches a folder excludes everything below it."""
    parts = relative.split("/")
    prefixes = ["/".join(parts[:n]) for n in range(1, len(parts) + 1)]
    excluded = False
    for line in open(path(".dockerignore")):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        negate = line.startswith("!")
        regex = dockerignore_regex(posixpath.normpath(line.lstrip("!").strip("/")))
        if any(regex.match(prefix) for prefix in prefixes):
            excluded = not negate
    return excluded


def check_dockerfile(file=None):
    """FILE: a Dockerfile to check instead of the repository's."""
    steps = dockerfile_instructions(file or path("Dockerfile"))
    args = {}
    for _, keyword, rest in steps:
        if keyword == "ARG" and "=" in rest:
            name, _, value = rest.partition("=")
            args.setdefault(name.strip(), value.strip())
    stages = [s for s in dict.fromkeys(stage for stage, _, _ in steps) if s]
    expect(len(stages) >= 2, "Dockerfile: expected a multi-stage build")
    parent = {}
    for stage, keyword, rest in steps:
        if keyword != "FROM":
            continue
        image = re.sub(r"\$\{(\w+)\}", lambda m: args.get(m.group(1), ""),
                       rest.split()[0])
        if image in parent:
            parent[stage] = image  # an earlier stage
            continue
        parent[stage] = None
        expect(image == CONTRACT["base_image"],
               f"Dockerfile: stage {stage} is FROM {image}, expected {CONTRACT['base_image']}")

    def lineage(name):
        chain = []
        while name:
            chain.insert(0, name)
            name = parent.get(name)
        return chain

    def stage_steps(name, kind):
        """The KIND instructions of stage NAME and the stages it is FROM."""
        chain = lineage(name)
        return [rest for stage, keyword, rest in steps if stage in chain and keyword == kind]

    expect("build" in stages, "Dockerfile: no stage named build")
    runtime = stages[-1]
    check_build_stage(stage_steps)
    check_runtime_stage(stage_steps, "build", runtime, "build")
    expect(not any("cuda" in s for s in lineage(runtime)),
           f"Dockerfile: the default image (last stage {runtime}) must not need a CUDA stage")
    if expect("runtime-cuda" in stages, "Dockerfile: no runtime-cuda stage for GPU nodes"):
        check_runtime_stage(stage_steps, "build-cuda", "runtime-cuda", "build-cuda")
        check_cuda_stages(stage_steps, lineage)
    check_build_context()


def check_build_stage(stage_steps):
    """The build's package list comes from scripts/packages.txt itself."""
    wanted = package_list()
    copies = [c.split() for c in stage_steps("build", "COPY")]
    packages_dest = next((c[-1] for c in copies if c[:1] == ["scripts/packages.txt"]), None)
    if expect(packages_dest, "Dockerfile: build stage does not COPY scripts/packages.txt"):
        runs = " ; ".join(stage_steps("build", "RUN"))
        match = re.search(r"(grep\s.*?)\s+" + re.escape(packages_dest) +
                          r"\s*>\s*([^\s;]+)", runs)
        if expect(match, "Dockerfile: no 'grep ... packages.txt > LIST' in the build stage"):
            filtered = run_filter(match.group(1), path("scripts/packages.txt"))
            expect(filtered == wanted,
                   "Dockerfile: its filter of packages.txt yields "
                   f"{filtered}, scripts/packages.txt lists {wanted}")
            installs = re.findall(r"apt-get\s+install", runs)
            expect(len(installs) == 1 and re.search(
                r"xargs\s+-a\s+" + re.escape(match.group(2)) + r"\s+apt-get\s+install\s", runs),
                "Dockerfile: the build stage must install only 'xargs -a LIST apt-get install'")
    setup = open(path("scripts/setup")).read()
    setup_filter = re.search(r"(grep\s+-v\s+-E\s+'[^']*')", setup)
    if setup_filter:
        expect(run_filter(setup_filter.group(1), path("scripts/packages.txt")) == wanted,
               "scripts/setup filters packages.txt differently from the Dockerfile")


def check_runtime_stage(stage_steps, build, runtime, build_dir):
    """RUNTIME installs only the packages derived in BUILD, copies its
    binaries from BUILD_DIR under /src and keeps the image contract."""
    runtime_runs = " ; ".join(stage_steps(runtime, "RUN"))
    runtime_copies = [c.split() for c in stage_steps(runtime, "COPY")]
    derived = re.search(r"deploy/docker/runtime-packages\.sh\s+([^>;]*)>\s*([^\s;]+)",
                        " ; ".join(stage_steps(build, "RUN")))
    binaries = []
    if expect(derived, f"Dockerfile: stage {build} does not run deploy/docker/runtime-packages.sh"):
        binaries = derived.group(1).split()
        listed = derived.group(2)
        expect(any(c[0] == "--from=" + build and listed in c[1:-1] for c in runtime_copies),
               f"Dockerfile: stage {runtime} does not copy {listed} from {build}")
        installs = re.findall(r"apt-get\s+install", runtime_runs)
        expect(len(installs) == 1 and re.search(
            r"xargs\s+-a\s+" + re.escape(listed) + r"\s+apt-get\s+install\s", runtime_runs),
            f"Dockerfile: stage {runtime} must install only the derived list")
        for binary in binaries:
            expect(binary.startswith(build_dir + "/"),
                   f"Dockerfile: runtime-packages.sh reads {binary}, not a {build_dir}/ output")
    expected_binaries = {f"{build_dir}/" + CONTRACT["server_binary"],
                         f"{build_dir}/" + CONTRACT["client_binary"]}
    expect(set(binaries) == expected_binaries,
           f"Dockerfile: runtime packages derive from {binaries}, expected {expected_binaries}")
    workdir = (stage_steps(build, "WORKDIR") or ["/"])[-1]
    copied = set()
    for c in runtime_copies:
        if c[0] == "--from=" + build:
            copied |= {posixpath.relpath(s, workdir) for s in c[1:-1]}
            if any(s.endswith("mgserver") for s in c[1:-1]):
                expect(c[-1].rstrip("/") in ("/usr/local/bin", "/usr/bin"),
                       "Dockerfile: binaries must land in a folder on PATH")
    expect(expected_binaries <= copied,
           f"Dockerfile: stage {runtime} copies {copied}, needs {expected_binaries}")
    build_runs = " ".join(stage_steps(build, "RUN"))
    expect(re.search(r"--target\s+mgserver\s+mgclient", build_runs),
           f"Dockerfile: stage {build} must build the mgserver and mgclient targets")
    expect(re.search(rf"-B\s+(/src/)?{build_dir}\b", build_runs) and workdir == "/src",
           f"Dockerfile: build folder must be /src/{build_dir} (paths above depend on it)")

    # User, volumes, ports, health check, entry point.
    user = CONTRACT["user"]
    expect(re.search(rf"useradd\b[^;]*--uid\s+{user['uid']}\b[^;]*\b{user['name']}\b", runtime_runs),
           f"Dockerfile: no useradd of {user['name']} with uid {user['uid']}")
    users = stage_steps(runtime, "USER")
    expect(users and users[-1].split(":")[0] in (str(user["uid"]), user["name"]),
           f"Dockerfile: stage {runtime} must end as USER {user['uid']}")
    expect(users and users[-1].split(":")[0] == str(user["uid"]),
           "Dockerfile: USER must be numeric so runAsNonRoot can verify it")
    volumes = [v for rest in stage_steps(runtime, "VOLUME") for v in exec_form(rest, "VOLUME")]
    expect(sorted(volumes) == sorted(CONTRACT["volumes"]),
           f"Dockerfile: VOLUME {volumes}, expected {CONTRACT['volumes']}")
    exposed = sorted(int(p.split("/")[0]) for rest in stage_steps(runtime, "EXPOSE")
                     for p in rest.split())
    expect(exposed == sorted([GRPC_PORT, METRICS_PORT]),
           f"Dockerfile: EXPOSE {exposed}, expected {GRPC_PORT} and {METRICS_PORT}")
    health = stage_steps(runtime, "HEALTHCHECK")
    if expect(len(health) == 1, "Dockerfile: expected one HEALTHCHECK"):
        command = health[0].split(" CMD ", 1)
        expect(len(command) == 2 and exec_form(command[1], "HEALTHCHECK CMD") ==
               CONTRACT["healthcheck"],
               f"Dockerfile: HEALTHCHECK must run {CONTRACT['healthcheck']}")
    entry = stage_steps(runtime, "ENTRYPOINT")
    expect(entry and exec_form(entry[-1], "ENTRYPOINT") == CONTRACT["entrypoint"],
           f"Dockerfile: ENTRYPOINT must be {CONTRACT['entrypoint']}")
    cmd = stage_steps(runtime, "CMD")
    expect(not cmd or exec_form(cmd[-1], "CMD") == [],
           "Dockerfile: CMD must stay empty so arguments append to the entry point")


def env_values(stage_steps, stage):
    """ENV NAME=VALUE pairs of STAGE and its parents."""
    values = {}
    for rest in stage_steps(stage, "ENV"):
        for item in shlex.split(rest):
            name, _, value = item.partition("=")
            values[name] = value
    return values


def check_cuda_stages(stage_steps, lineage):
    """build-cuda configures against the libtorch build context, and
    runtime-cuda copies its libraries and runs on the GPU by default."""
    runs = " ".join(stage_steps("build-cuda", "RUN"))
    copies = [c.split() for c in stage_steps("build-cuda", "COPY")]
    libtorch = next((c[-1] for c in copies if c[0] == "--from=libtorch"), None)
    if expect(libtorch, "Dockerfile: build-cuda does not COPY --from=libtorch (the build context)"):
        expect(re.search(r"-DCMAKE_PREFIX_PATH=" + re.escape(libtorch) + r"\b", runs),
               f"Dockerfile: build-cuda must configure with -DCMAKE_PREFIX_PATH={libtorch}")
        expect(re.search(r"MG_COPIED_LIBRARY_DIRS=" + re.escape(libtorch) + r"/lib\b", runs),
               "Dockerfile: build-cuda's runtime-packages.sh must skip LibTorch's own libraries")
        runtime_copies = [c.split() for c in stage_steps("runtime-cuda", "COPY")]
        expect(any(c[0] == "--from=build-cuda" and c[1:] == [libtorch + "/lib", libtorch + "/lib"]
                   for c in runtime_copies),
               f"Dockerfile: runtime-cuda must copy {libtorch}/lib from build-cuda")
        env = env_values(stage_steps, "runtime-cuda")
        expect(libtorch + "/lib" in env.get("LD_LIBRARY_PATH", "").split(":"),
               f"Dockerfile: runtime-cuda needs {libtorch}/lib on LD_LIBRARY_PATH")
        expect(env.get("MG_DEVICE") == "cuda", "Dockerfile: runtime-cuda must set MG_DEVICE=cuda")
        expect("compute" in env.get("NVIDIA_DRIVER_CAPABILITIES", "").split(","),
               "Dockerfile: runtime-cuda needs NVIDIA_DRIVER_CAPABILITIES with compute")
    expect(lineage("runtime-cuda")[:-1] == lineage("runtime")[:-1],
           "Dockerfile: runtime-cuda and runtime must share one base (one image contract)")


def check_build_context():
    """What the Dockerfile copies and CMake needs is not ignored."""
    needed = ["CMakeLists.txt", "scripts/packages.txt", "deploy/docker/runtime-packages.sh"]
    needed += re.findall(r"add_subdirectory\((\w+)\)", open(path("CMakeLists.txt")).read())
    for relative in needed:
        expect(os.path.exists(path(relative)), f"{relative}: missing")
        expect(not dockerignore_excludes(relative),
               f".dockerignore: excludes {relative}, which the image build needs")
    for relative in ("build", "build-dep", ".git", "mgserve-data"):
        expect(dockerignore_excludes(relative), f".dockerignore: should exclude {relative}")


# ---------------------------------------------------------- server config
def parse_config(text, where):
    """mgserver --config text: key = value lines."""
    values = {}
    for number, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        key, sep, value = line.partition("=")
        key, value = key.strip(), value.strip()
        if not expect(sep and key and value, f"{where}:{number}: not 'key = value': {line}"):
            continue
        expect(key in FLAGS, f"{where}:{number}: unknown server option '{key}'")
        expect(key not in FIXED and key != "config",
               f"{where}:{number}: '{key}' is set by the image's entry point flags, which win")
        values[key] = value
    return values


def check_env(env, where):
    for name in env:
        if not name.startswith("MG_"):
            continue
        flag = name[3:].lower().replace("_", "-")
        expect(flag in FLAGS, f"{where}: {name} names no server option")
        expect(flag not in FIXED, f"{where}: {name} is overridden by the entry point flag --{flag}")


def cpu_cores(quantity):
    quantity = str(quantity)
    return float(quantity[:-1]) / 1000 if quantity.endswith("m") else float(quantity)


# -------------------------------------------------------------- kubernetes
def check_kubernetes():
    folder = path("deploy/kubernetes")
    documents = {}
    for root, _, files in os.walk(folder):
        for name in sorted(files):
            if name.endswith((".yaml", ".yml")):
                file = os.path.join(root, name)
                documents[os.path.relpath(file, folder)] = load_yaml_all(file)
    kustomization = documents.get("kustomization.yaml", [{}])[0]
    for resource in kustomization.get("resources", []):
        expect(resource in documents, f"kustomization.yaml: {resource} does not exist")
    objects = [(file, d) for file, docs in documents.items() for d in docs
               if d.get("kind") != "Kustomization"]

    def named(kind):
        return {d["metadata"]["name"]: d for _, d in objects if d.get("kind") == kind}

    configmaps, secrets, claims = named("ConfigMap"), named("Secret"), named("PersistentVolumeClaim")
    services = named("Service")
    every_workload = [(f, d) for f, d in objects if d.get("kind") in ("Deployment", "StatefulSet")]

    def runs_mgserver(workload):
        images = [c.get("image", "") for c in workload["spec"]["template"]["spec"]["containers"]]
        return any(i.split(":")[0].split("/")[-1] == "mgserve" for i in images)

    # Other workloads (the scale-out's PostgreSQL) only need matching labels.
    workloads = [(f, d) for f, d in every_workload if runs_mgserver(d)]
    other_labels = [d["spec"]["template"]["metadata"].get("labels", {})
                    for _, d in every_workload if not runs_mgserver(d)]
    expect(any(d["kind"] == "Deployment" for _, d in workloads), "deploy/kubernetes: no Deployment")
    for file, d in objects:
        expect(d.get("apiVersion") and d.get("metadata", {}).get("name"),
               f"{file}: every object needs apiVersion and metadata.name")
    for name, claim in claims.items():
        expect(claim["spec"]["resources"]["requests"].get("storage"),
               f"PersistentVolumeClaim {name}: no storage request")
    pod_labels = []
    for file, workload in workloads:
        where = f"{file} ({workload['kind']} {workload['metadata']['name']})"
        spec = workload["spec"]
        template = spec["template"]
        labels = template["metadata"].get("labels", {})
        pod_labels.append(labels)
        selector = spec["selector"]["matchLabels"]
        expect(selector.items() <= labels.items(), f"{where}: selector does not match the pod labels")
        pod = template["spec"]
        security = pod.get("securityContext", {})
        expect(security.get("runAsUser") == UID and security.get("runAsNonRoot") is True,
               f"{where}: must run as non-root uid {UID} (the image's user)")
        expect(security.get("fsGroup") == UID, f"{where}: fsGroup {UID} keeps /data writable")
        annotations = template["metadata"].get("annotations", {})
        expect(annotations.get("prometheus.io/port") == str(METRICS_PORT) and
               annotations.get("prometheus.io/path") == PATHS["metrics"],
               f"{where}: prometheus.io annotations must point at {METRICS_PORT}{PATHS['metrics']}")
        volumes = {v["name"]: v for v in pod.get("volumes", [])}
        for template_claim in spec.get("volumeClaimTemplates", []):
            volumes[template_claim["metadata"]["name"]] = {"claimTemplate": template_claim}
        containers = pod["containers"]
        expect(len(containers) == 1, f"{where}: expected one container")
        container = containers[0]
        expect("command" not in container, f"{where}: 'command' would replace the image's entry point")
        ports = {p["name"]: p["containerPort"] for p in container.get("ports", [])}
        expect(ports == {"grpc": GRPC_PORT, "metrics": METRICS_PORT},
               f"{where}: container ports {ports}, expected grpc {GRPC_PORT} and metrics {METRICS_PORT}")

        def probe_port(probe):
            port = probe.get("port")
            return ports.get(port, port)

        def http_probe(name, allowed):
            probe = container.get(name)
            if not expect(probe, f"{where}: no {name}"):
                return
            if "grpc" in probe:
                expect(probe_port(probe["grpc"]) == GRPC_PORT and
                       probe["grpc"].get("service", "") in CONTRACT["health_services"],
                       f"{where}: {name} gRPC probe must target {GRPC_PORT} and a served health service")
                expect(name != "readinessProbe" or "grpc" in allowed, f"{where}: {name} must use HTTP")
                return
            get = probe.get("httpGet", {})
            expect(probe_port(get) == METRICS_PORT and get.get("path") in allowed,
                   f"{where}: {name} must GET one of {allowed} on {METRICS_PORT}, got {get}")

        http_probe("readinessProbe", [PATHS["readiness"]])
        http_probe("livenessProbe", [PATHS["liveness"]])
        if "startupProbe" in container:
            http_probe("startupProbe", [PATHS["liveness"]])
        resources = container.get("resources", {})
        for kind in ("requests", "limits"):
            for resource in ("cpu", "memory"):
                expect(resource in resources.get(kind, {}), f"{where}: no {kind}.{resource}")
        mounts = {m["mountPath"]: m for m in container.get("volumeMounts", [])}

        def volume_at(mount_path):
            mount = mounts.get(mount_path)
            return (mount, volumes.get(mount["name"])) if mount else (None, None)

        env = {e["name"]: e for e in container.get("env", [])}
        config_text = "\n".join(  # every mounted ConfigMap's text
            v for m in container.get("volumeMounts", [])
            for v in configmaps.get(volumes.get(m["name"], {}).get("configMap", {}).get("name"),
                                    {}).get("data", {}).values())
        shared_store = "MG_STORE" in env or re.search(r"^\s*store\s*=\s*postgres", config_text, re.M)
        mount, volume = volume_at("/data")
        if shared_store and expect(volume, f"{where}: nothing mounted at /data"):
            # Replicas on one PostgreSQL store share the job files.
            claim = claims.get(volume.get("persistentVolumeClaim", {}).get("claimName"))
            if expect(claim, f"{where}: /data is not a PersistentVolumeClaim defined here"):
                expect(claim["spec"]["accessModes"] == ["ReadWriteMany"],
                       f"{where}: replicas of a shared store need a ReadWriteMany /data")
            store = env.get("MG_STORE", {})
            expect("value" not in store,
                   f"{where}: MG_STORE holds a password: take it from a Secret (valueFrom)")
            expect("MG_REPLICA" in env, f"{where}: MG_REPLICA (the pod name) names each replica")
            selects = lambda o: (o["spec"].get("selector", {}).get("matchLabels", {}).items()
                                 <= labels.items())
            expect(any(selects(b) for b in named("PodDisruptionBudget").values()),
                   f"{where}: no PodDisruptionBudget for the replicas")
            scalers = list(named("ScaledObject").values()) + list(named("HorizontalPodAutoscaler").values())
            expect(any(o["spec"]["scaleTargetRef"]["name"] == workload["metadata"]["name"]
                       for o in scalers), f"{where}: no ScaledObject or HorizontalPodAutoscaler")
        elif expect(volume, f"{where}: nothing mounted at /data"):
            expect(not mount.get("readOnly"), f"{where}: /data must be writable")
            claim = volume.get("claimTemplate") or claims.get(
                volume.get("persistentVolumeClaim", {}).get("claimName"))
            if expect(claim, f"{where}: /data is not a PersistentVolumeClaim defined here"):
                modes = claim["spec"]["accessModes"]
                expect(modes == ["ReadWriteOnce"], f"{where}: the SQLite store wants ReadWriteOnce")
                if workload["kind"] == "Deployment":
                    expect(spec.get("replicas", 1) == 1 and spec.get("strategy", {}).get("type") ==
                           "Recreate", f"{where}: one shared jobs.db needs replicas 1 and Recreate")
        mount, volume = volume_at("/models")
        if expect(volume, f"{where}: nothing mounted at /models"):
            expect(mount.get("readOnly") is True, f"{where}: /models must be mounted read-only")
            claim = claims.get(volume.get("persistentVolumeClaim", {}).get("claimName"))
            if expect(claim, f"{where}: /models is not a PersistentVolumeClaim defined here"):
                expect("ReadOnlyMany" in claim["spec"]["accessModes"],
                       f"{where}: the shared model claim must offer ReadOnlyMany")
        if container.get("securityContext", {}).get("readOnlyRootFilesystem"):
            _, tmp = volume_at("/tmp")
            expect(tmp and "emptyDir" in tmp, f"{where}: a read-only root needs an emptyDir /tmp")

        def file_source(file_path, kind):
            """The (object, key) that provides FILE_PATH through a mount."""
            for mount_path, mount in mounts.items():
                if posixpath.dirname(file_path) == mount_path.rstrip("/"):
                    volume = volumes.get(mount["name"], {})
                    if kind == "configMap" and "configMap" in volume:
                        return configmaps.get(volume["configMap"]["name"]), "data"
                    if kind == "secret" and "secret" in volume:
                        return secrets.get(volume["secret"]["secretName"]), "stringData"
            return None, None

        arguments = container.get("args", [])
        expect(len(arguments) % 2 == 0, f"{where}: args must be --flag value pairs")
        given = dict(zip(arguments[::2], arguments[1::2]))
        for flag in given:
            expect(flag.startswith("--") and flag[2:] in FLAGS and flag[2:] not in FIXED,
                   f"{where}: argument {flag} is not a server flag the deployment may set")
        check_env({e["name"]: e.get("value") for e in container.get("env", [])}, where)
        config_path = given.get("--config")
        config = {}
        if expect(config_path, f"{where}: no --config argument"):
            config_map, field = file_source(config_path, "configMap")
            key = posixpath.basename(config_path)
            if expect(config_map and key in config_map.get(field, {}),
                      f"{where}: {config_path} is not a key of a mounted ConfigMap"):
                config = parse_config(config_map["data"][key], f"ConfigMap {key}")
                tokens = config.get("tokens")
                if expect(tokens, f"ConfigMap {key}: no tokens file (authentication off)"):
                    secret, field = file_source(tokens, "secret")
                    contents = (secret or {}).get(field, {}).get(posixpath.basename(tokens))
                    if expect(contents, f"{where}: tokens file {tokens} is not a mounted Secret key"):
                        for line in contents.splitlines():
                            expect(len(line.split()) == 2, f"Secret tokens: not 'TOKEN TENANT': {line}")
                workers = int(config.get("workers", 1))
                threads = int(config.get("threads-per-worker", 0))
                limit = cpu_cores(resources.get("limits", {}).get("cpu", 0))
                expect(0 < workers * threads <= limit,
                       f"{where}: workers x threads-per-worker = {workers * threads} exceeds the "
                       f"CPU limit {limit} (or threads-per-worker is unset)")
        grace = pod.get("terminationGracePeriodSeconds", 30)
        drain = float(config.get("shutdown-grace-seconds", 0)) if config_path else 0
        expect(0 < drain < grace, f"{where}: shutdown-grace-seconds ({drain}) must be set and "
               f"end before terminationGracePeriodSeconds ({grace}) kills the pod")
        if workload["kind"] == "StatefulSet":
            headless = services.get(spec.get("serviceName"))
            expect(headless and headless["spec"].get("clusterIP") == "None",
                   f"{where}: serviceName must name a headless Service")
    for name, service in services.items():
        selector = service["spec"].get("selector", {})
        if any(selector.items() <= labels.items() for labels in other_labels):
            continue  # e.g. the scale-out's PostgreSQL
        expect(any(selector.items() <= labels.items() for labels in pod_labels),
               f"Service {name}: selector matches no workload")
        numbers = {p["name"]: p["port"] for p in service["spec"]["ports"]}
        expect(numbers == {"grpc": GRPC_PORT, "metrics": METRICS_PORT},
               f"Service {name}: ports {numbers}, expected grpc {GRPC_PORT}, metrics {METRICS_PORT}")
        for port in service["spec"]["ports"]:
            expect(port.get("targetPort") in (port["name"], port["port"]),
                   f"Service {name}: port {port['name']} targets {port.get('targetPort')}")
    for monitor in named("PodMonitor").values():
        selector = monitor["spec"]["selector"]["matchLabels"]
        expect(any(selector.items() <= labels.items() for labels in pod_labels),
               "PodMonitor: selector matches no workload")
        for endpoint in monitor["spec"]["podMetricsEndpoints"]:
            expect(endpoint.get("port") == "metrics" and endpoint.get("path") == PATHS["metrics"],
                   "PodMonitor: must scrape the metrics port at /metrics")
            relabel = [{k[0].lower() + k[1:]: v for k, v in r.items()}
                       for r in endpoint.get("metricRelabelings", [])]
            expect(relabel == job_relabelling(), "PodMonitor: metric relabelling differs from "
                   "deploy/prometheus/prometheus.yml")
        labels = [labels.get(monitor["spec"].get("jobLabel")) for labels in pod_labels]
        expect(set(labels) == {scrape_job_name()},
               f"PodMonitor: jobLabel gives job {labels}, the alerts expect {scrape_job_name()}")


# ------------------------------------------------------------- prometheus
def prometheus_config():
    return load_yaml_all(path("deploy/prometheus/prometheus.yml"))[0]


def scrape_job():
    jobs = prometheus_config()["scrape_configs"]
    expect(len(jobs) == 1, "prometheus.yml: expected one scrape job")
    return jobs[0]


def scrape_job_name():
    return scrape_job()["job_name"]


def job_relabelling():
    """prometheus.yml's metric relabelling, with snake_case keys."""
    convert = {"source_labels": "sourceLabels", "target_label": "targetLabel"}
    return [{convert.get(k, k): v for k, v in r.items()}
            for r in scrape_job().get("metric_relabel_configs", [])]


# ---------------------------------------------------------------- compose
def check_compose():
    compose_file = path("deploy/compose.yaml")
    compose = load_yaml_all(compose_file)[0]
    base = os.path.dirname(compose_file)
    services = compose.get("services", {})
    expect({"mgserver", "prometheus", "grafana"} <= services.keys(),
           "compose.yaml: needs services mgserver, prometheus and grafana")
    declared_volumes = set((compose.get("volumes") or {}).keys())

    def mounts(service):
        """{container path: (source, read_only, is_named_volume)}"""
        result = {}
        for entry in services[service].get("volumes", []):
            # ${VAR:-default} as compose expands it with VAR unset.
            parts = re.sub(r"\$\{\w+:-([^}]*)\}", r"\1", entry).split(":")
            source, target = parts[0], parts[1]
            named = not source.startswith((".", "/"))
            if named:
                expect(source in declared_volumes, f"compose.yaml: volume {source} not declared")
            else:
                source = os.path.normpath(os.path.join(base, source))
            result[target] = (source, len(parts) > 2 and "ro" in parts[2].split(","), named)
        return result

    def published(service):
        ports = {}
        for entry in services[service].get("ports", []):
            parts = str(entry).split(":")
            ports[int(parts[-1])] = parts[0] if len(parts) == 3 else "0.0.0.0"
        return ports

    server = services.get("mgserver", {})
    build = server.get("build", {})
    expect(os.path.normpath(os.path.join(base, build.get("context", ""))) == SOURCE and
           os.path.exists(os.path.join(SOURCE, build.get("dockerfile", "Dockerfile"))),
           "compose.yaml: mgserver must build the repository's Dockerfile")
    expect("entrypoint" not in server and "command" not in server,
           "compose.yaml: mgserver must keep the image's entry point")
    environment = server.get("environment", {})
    check_env(environment, "compose.yaml mgserver")
    stop = re.fullmatch(r"(\d+)([sm])", str(server.get("stop_grace_period", "10s")))
    stop_seconds = int(stop.group(1)) * (60 if stop.group(2) == "m" else 1) if stop else 10
    drain = float(environment.get("MG_SHUTDOWN_GRACE_SECONDS", 0))
    expect(0 < drain < stop_seconds, f"compose.yaml: MG_SHUTDOWN_GRACE_SECONDS ({drain}) must be "
           f"set and end before stop_grace_period ({stop_seconds}s) kills the server")
    ports = published("mgserver")
    expect(set(ports) == {GRPC_PORT, METRICS_PORT},
           f"compose.yaml: mgserver publishes {sorted(ports)}, expected {GRPC_PORT} and {METRICS_PORT}")
    server_mounts = mounts("mgserver")
    expect("/data" in server_mounts and not server_mounts["/data"][1],
           "compose.yaml: mgserver needs a writable /data volume")
    expect("/models" in server_mounts and server_mounts["/models"][1],
           "compose.yaml: mgserver needs /models mounted read-only")

    # Prometheus: its config file is this repository's, scraping mgserver.
    prometheus = services.get("prometheus", {})
    arguments = dict(a.lstrip("-").split("=", 1) for a in prometheus.get("command", []))
    config_path = arguments.get("config.file", "/etc/prometheus/prometheus.yml")
    prometheus_mounts = mounts("prometheus")
    folder = prometheus_mounts.get(posixpath.dirname(config_path), (None,))[0]
    expect(folder == path("deploy/prometheus"),
           f"compose.yaml: {config_path} is not deploy/prometheus/prometheus.yml")
    expect("/prometheus" in prometheus_mounts or arguments.get("storage.tsdb.path") in
           prometheus_mounts, "compose.yaml: Prometheus' storage is not on a volume")
    job = scrape_job()
    targets = [t for c in job.get("static_configs", []) for t in c["targets"]]
    expect(targets == [f"mgserver:{METRICS_PORT}"],
           f"prometheus.yml: targets {targets}, expected mgserver:{METRICS_PORT}")
    expect(job.get("metrics_path", "/metrics") == PATHS["metrics"], "prometheus.yml: metrics_path")
    rule_dir = path("deploy/prometheus")
    for rule_file in prometheus_config().get("rule_files", []):
        expect(os.path.exists(os.path.join(rule_dir, rule_file)),
               f"prometheus.yml: rule file {rule_file} is not in deploy/prometheus")
    prometheus_port = int(arguments.get("web.listen-address", ":9090").rsplit(":", 1)[1])

    # Grafana: provisioning folder, data source on the prometheus service,
    # dashboards folder holding the dashboard.
    grafana_mounts = mounts("grafana")
    provisioning = grafana_mounts.get("/etc/grafana/provisioning", (None,))[0]
    if expect(provisioning == path("deploy/grafana/provisioning"),
              "compose.yaml: Grafana must mount deploy/grafana/provisioning"):
        datasources = load_yaml_all(path("deploy/grafana/provisioning/datasources/prometheus.yml"))
        sources = datasources[0]["datasources"]
        expect([s["url"] for s in sources] == [f"http://prometheus:{prometheus_port}"],
               f"grafana data source must be http://prometheus:{prometheus_port}")
        # The dashboard picks its source by a datasource variable, so that it
        # imports into any Grafana; the compose stack provisions one to pick.
        dashboard = json.load(open(path("deploy/grafana/dashboards/mgserve.json")))
        variables = {v["name"]: v for v in dashboard.get("templating", {}).get("list", [])}
        source_variable = variables.get("datasource", {})
        expect(source_variable.get("type") == "datasource" and source_variable.get("query") == "prometheus",
               "dashboard: no datasource variable over Prometheus sources")
        used = {t.get("datasource", {}).get("uid") for p in dashboard["panels"]
                for t in p.get("targets", [])} | {p["datasource"]["uid"] for p in dashboard["panels"]}
        used |= {v["datasource"]["uid"] for v in variables.values() if "datasource" in v}
        expect(used == {"${datasource}"}, f"dashboard names data sources {used - {'${datasource}'}} instead of ${{datasource}}")
        expect(any(s["type"] == "prometheus" for s in sources), "grafana provisioning: no Prometheus data source")
        providers = load_yaml_all(path("deploy/grafana/provisioning/dashboards/mgserve.yml"))
        for provider in providers[0]["providers"]:
            folder = grafana_mounts.get(provider["options"]["path"], (None,))[0]
            expect(folder == path("deploy/grafana/dashboards"),
                   f"grafana provider path {provider['options']['path']} is not the dashboards folder")
    expect(published("grafana") and published("prometheus"),
           "compose.yaml: Grafana and Prometheus should publish their ports")


# ------------------------------------------------------------------ promql
GRAFANA_VARIABLES = {"$__rate_interval": "5m", "$__interval": "1m", "$__range": "6h",
                     "$window": "1h", "$instance": ".*", "$term": "total"}
KEYWORDS = {"by", "without", "on", "ignoring", "group_left", "group_right", "and", "or",
            "unless", "offset", "bool", "inf", "nan", "sum", "min", "max", "avg", "group",
            "stddev", "stdvar", "count", "count_values", "bottomk", "topk", "quantile"}
TARGET_LABELS = {"instance", "job", "namespace", "pod"}


def dashboard_queries():
    dashboard = json.load(open(path("deploy/grafana/dashboards/mgserve.json")))
    exprs = [(f"panel '{p['title']}'", t["expr"]) for p in dashboard["panels"]
             for t in p.get("targets", [])]
    for variable in dashboard.get("templating", {}).get("list", []):
        if variable.get("type") == "query":
            query = variable["query"]
            query = query.get("query") if isinstance(query, dict) else query
            match = re.fullmatch(r"label_values\((.+),\s*(\w+)\)", query)
            if expect(match, f"dashboard variable {variable['name']}: unsupported query {query}"):
                exprs.append((f"variable ${variable['name']}", match.group(1)))
    return exprs


def alert_queries():
    rules = load_yaml_all(path("deploy/prometheus/alerts.yml"))[0]
    return [(f"alert {r['alert']}", r["expr"]) for g in rules["groups"] for r in g["rules"]]


def substitute(expr):
    for name, value in sorted(GRAFANA_VARIABLES.items(), key=lambda kv: -len(kv[0])):
        expr = expr.replace(name, value)
    return expr


def selectors(expr):
    """[(metric, {label names in its matcher})] of the series selectors."""
    text = re.sub(r'"(?:[^"\\]|\\.)*"', '""', expr)
    text = re.sub(r"\[[^\]]*\]", "", text)
    result = []
    for match in re.finditer(r"([a-zA-Z_:][a-zA-Z0-9_:]*)?\s*(\{[^}]*\})?", text):
        name, braces = match.group(1), match.group(2)
        if not name and not braces:
            continue
        after = text[match.end():].lstrip()
        before = text[:match.start()].rstrip()
        if name and (name in KEYWORDS or (after.startswith("(") and not braces)):
            continue
        # Labels listed after by/without/on/ignoring/group_*(…) are not series.
        if re.search(r"\b(by|without|on|ignoring|group_left|group_right)\s*\([^)]*$", before):
            continue
        labels = set(re.findall(r"([a-zA-Z_]\w*)\s*(?:=~|!~|!=|=)", braces or ""))
        result.append((name, labels))
    return result


def family(series):
    """The contract metric a series name belongs to, or None."""
    if series in METRICS:
        return series
    for suffix in ("_bucket", "_sum", "_count"):
        base = series[: -len(suffix)]
        if series.endswith(suffix) and METRICS.get(base, {}).get("type") == "histogram":
            return base
    return None


def check_promql():
    # Prometheus overwrites these on every scraped series (a metric's own
    # "job" becomes exported_job), so no server metric may use them.
    for metric, spec in METRICS.items():
        expect(not set(spec["labels"]) & TARGET_LABELS,
               f"contract: {metric} uses target label(s) {sorted(set(spec['labels']) & TARGET_LABELS)}")
    relabelled = {r["targetLabel"] for r in job_relabelling() if "targetLabel" in r}
    queries = dashboard_queries() + alert_queries()
    with tempfile.NamedTemporaryFile("w", suffix=".yml", delete=False) as rules:
        yaml.safe_dump({"groups": [{"name": "syntax", "rules": [
            {"record": f"syntax:query_{i}", "expr": substitute(e)}
            for i, (_, e) in enumerate(queries)]}]}, rules)
    checked = subprocess.run(["promtool", "check", "rules", rules.name],
                             capture_output=True, text=True)
    os.unlink(rules.name)
    expect(checked.returncode == 0, "promtool rejects a query:\n" + checked.stdout + checked.stderr)
    used = set()
    for where, expr in queries:
        for series, labels in selectors(substitute(expr)):
            if not expect(series, f"{where}: selector without a metric name"):
                continue
            if series == "up":
                continue
            metric = family(series)
            if not expect(metric, f"{where}: '{series}' is not a metric of the server contract"):
                continue
            used.add(metric)
            allowed = set(METRICS[metric]["labels"]) | TARGET_LABELS | relabelled
            if series.endswith("_bucket"):
                allowed.add("le")
            expect(labels <= allowed, f"{where}: {series} has no label(s) {sorted(labels - allowed)}")
    for metric in ("mg_queue_depth", "mg_jobs_finished_total", "mg_nonfinite_events_total"):
        expect(any(metric in e for _, e in alert_queries()), f"alerts.yml: no alert on {metric}")
    print("metrics used:", " ".join(sorted(used)))


# -------------------------------------------------------------------- live
def check_live(metrics_file):
    """Every contract metric and every queried series is in /metrics."""
    types, samples = {}, {}
    for line in open(metrics_file):
        line = line.strip()
        if line.startswith("# TYPE "):
            _, _, name, kind = line.split()[:4]
            types[name] = kind
        elif line and not line.startswith("#"):
            match = re.match(r"([a-zA-Z_:][a-zA-Z0-9_:]*)(\{(.*)\})?\s", line)
            if expect(match, f"/metrics: unparsable sample line: {line}"):
                labels = dict(re.findall(r'(\w+)="((?:[^"\\]|\\.)*)"', match.group(3) or ""))
                samples.setdefault(match.group(1), []).append(labels)
    for metric, spec in METRICS.items():
        expect(types.get(metric) == spec["type"],
               f"/metrics: {metric} has TYPE {types.get(metric)}, contract says {spec['type']}")
        series = samples.get(metric + ("_count" if spec["type"] == "histogram" else ""), [])
        # mg_job_loss has series only while jobs run.
        expect(series or metric == "mg_job_loss", f"/metrics: {metric} has no samples at start-up")
        for labels in series:
            expect(set(labels) == set(spec["labels"]),
                   f"/metrics: {metric} has labels {sorted(labels)}, contract says {spec['labels']}")
    for metric, label, values in (("mg_jobs", "state", CONTRACT_STATES),
                                  ("mg_jobs_finished_total", "outcome", CONTRACT_OUTCOMES)):
        present = {s.get(label) for s in samples.get(metric, [])}
        expect(present >= values, f"/metrics: {metric} lacks {label}s {sorted(values - present)}")
    for where, expr in dashboard_queries() + alert_queries():
        for series, _ in selectors(substitute(expr)):
            if series and series != "up":
                # A family with a TYPE line but no series yet (mg_job_loss
                # while no job runs) still counts as present.
                expect(series in samples or series in types,
                       f"{where}: {series} is not in the server's /metrics")


CONTRACT_STATES = {"queued", "running", "succeeded", "failed", "cancelled"}
CONTRACT_OUTCOMES = {"succeeded", "failed", "cancelled"}


# ------------------------------------------------------------ conventions
# The objects scale-out/ shares with the single replica: its deployment.yaml
# names them in its apply instructions.
SCALE_OUT_SHARED = ["configmap.yaml", "secret.yaml", "pvc-models.yaml", "service.yaml",
                    "networkpolicy.yaml"]


def manifest_sets():
    """(name, objects, pinned images) of each deployable set of manifests:
    deploy/kubernetes, deploy/kubernetes/scale-out with what it shares and
    the GPU overlay deploy/kubernetes-gpu."""
    def kustomized(folder, only=None):
        kustomization = load_yaml_all(os.path.join(folder, "kustomization.yaml"))[0]
        resources = [r for r in kustomization.get("resources", []) if only is None or r in only]
        objects = []
        for resource in resources:
            for d in load_yaml_all(os.path.join(folder, resource)):
                objects.append(dict(d, _file=resource))
        return objects, {i["name"]: i for i in kustomization.get("images", [])}

    single = path("deploy/kubernetes")
    scale_out = os.path.join(single, "scale-out")
    single_objects, single_images = kustomized(single)
    own, scale_images = kustomized(scale_out)
    shared, _ = kustomized(single, SCALE_OUT_SHARED)
    instructions = open(os.path.join(scale_out, "deployment.yaml")).read()
    for name in SCALE_OUT_SHARED:
        expect(f"deploy/kubernetes/{name}" in instructions,
               f"scale-out/deployment.yaml: the apply instructions omit {name}")
    gpu_objects, gpu_images = gpu_overlay(single_objects, single_images)
    return [("deploy/kubernetes", single_objects, single_images),
            ("deploy/kubernetes/scale-out", own + shared, scale_images),
            (GPU_SET, gpu_objects, gpu_images)]


GPU_SET = "deploy/kubernetes-gpu"


def json_patch(document, operations):
    """DOCUMENT with the RFC 6902 add/replace OPERATIONS applied (all that
    the overlays use); a path that does not resolve is a problem."""
    document = json.loads(json.dumps(document))
    for op in operations:
        keys = [k.replace("~1", "/").replace("~0", "~") for k in op["path"].split("/")[1:]]
        if not expect(op["op"] in ("add", "replace"),
                      f"{GPU_SET}: patch op {op['op']} is not checked here"):
            continue
        node = document
        for key in keys[:-1]:
            node = node[int(key)] if isinstance(node, list) else node.setdefault(key, {})
        if isinstance(node, list):
            node.insert(int(keys[-1]), op["value"])
        else:
            node[keys[-1]] = op["value"]
    return document


def gpu_overlay(base_objects, base_images):
    """The GPU overlay's objects: deploy/kubernetes with its patches and
    images applied, as kubectl apply -k would."""
    folder = path(GPU_SET)
    kustomization = load_yaml_all(os.path.join(folder, "kustomization.yaml"))[0]
    expect(kustomization.get("resources") == ["../kubernetes"],
           f"{GPU_SET}/kustomization.yaml: resources must be the single-replica set ../kubernetes")
    objects = []
    for d in base_objects:
        for patch in kustomization.get("patches", []):
            target = patch.get("target", {})
            if d.get("kind") == target.get("kind") and d["metadata"]["name"] == target.get("name"):
                d = dict(json_patch(d, yaml.safe_load(patch["patch"])),
                         _file="kustomization.yaml")
        objects.append(d)
    images = dict(base_images)
    images.update({i["name"]: i for i in kustomization.get("images", [])})
    check_gpu_workload(objects, images)
    return objects, images


def check_gpu_workload(objects, images):
    """The GPU set runs the CUDA image (the Dockerfile's runtime-cuda target,
    tagged -cuda) on whole GPUs of the NVIDIA device plugin, and tolerates
    the GPU nodes' taint."""
    servers = [d for d in objects if d.get("kind") == "Deployment" and
               d["metadata"]["name"] == "mgserve"]
    if not expect(len(servers) == 1, f"{GPU_SET}: no Deployment mgserve"):
        return
    pod = servers[0]["spec"]["template"]["spec"]
    resources = pod["containers"][0].get("resources", {})
    gpus = resources.get("limits", {}).get("nvidia.com/gpu")
    expect(isinstance(gpus, int) and gpus >= 1,
           f"{GPU_SET}: mgserver needs a whole nvidia.com/gpu limit, got {gpus}")
    expect(resources.get("requests", {}).get("nvidia.com/gpu") in (None, gpus),
           f"{GPU_SET}: the nvidia.com/gpu request must equal the limit")
    expect(any(t.get("key") == "nvidia.com/gpu" for t in pod.get("tolerations", [])),
           f"{GPU_SET}: mgserver must tolerate the nvidia.com/gpu taint")
    tag = images.get("mgserve", {}).get("newTag", "")
    expect(tag.endswith("-cuda"),
           f"{GPU_SET}/kustomization.yaml: mgserve's tag {tag!r} must name the CUDA image (-cuda)")


def check_pod_security(where, pod):
    """The Pod Security Standards' restricted profile."""
    security = pod.get("securityContext", {})
    expect(security.get("runAsNonRoot") is True, f"{where}: runAsNonRoot must be true")
    for key in ("hostNetwork", "hostPID", "hostIPC"):
        expect(not pod.get(key), f"{where}: {key} is not allowed")
    expect(not any("hostPath" in v for v in pod.get("volumes", [])), f"{where}: no hostPath volumes")
    for container in pod["containers"] + pod.get("initContainers", []):
        context = container.get("securityContext", {})
        seccomp = context.get("seccompProfile", security.get("seccompProfile", {}))
        expect(seccomp.get("type") in ("RuntimeDefault", "Localhost"),
               f"{where}: container {container['name']} needs seccompProfile RuntimeDefault")
        expect(context.get("allowPrivilegeEscalation") is False,
               f"{where}: container {container['name']} must set allowPrivilegeEscalation: false")
        expect(not context.get("privileged"), f"{where}: container {container['name']} is privileged")
        capabilities = context.get("capabilities", {})
        expect("ALL" in capabilities.get("drop", []),
               f"{where}: container {container['name']} must drop ALL capabilities")
        expect(set(capabilities.get("add", [])) <= {"NET_BIND_SERVICE"},
               f"{where}: container {container['name']} adds capabilities {capabilities.get('add')}")


def check_network_policy(where, policy, serves_clients):
    """mgserve: gRPC open, metrics from Prometheus only; anything else: only
    from the mgserve pods."""
    expect("Ingress" in policy.get("policyTypes", []), f"{where}: NetworkPolicy without Ingress")
    open_ports, prometheus_ports = set(), set()
    for rule in policy.get("ingress", []):
        ports = {p.get("port") for p in rule.get("ports", [])}
        expect(ports, f"{where}: a NetworkPolicy rule opens every port")
        sources = rule.get("from")

        def only(name):
            return sources and all(s.get("podSelector", {}).get("matchLabels", {}).get(
                "app.kubernetes.io/name") == name for s in sources)

        if not serves_clients:
            expect(only("mgserve"), f"{where}: NetworkPolicy admits sources other than mgserve: {sources}")
        elif not sources:
            open_ports |= ports
        elif only("prometheus"):
            prometheus_ports |= ports
        else:
            fail(f"{where}: NetworkPolicy admits sources other than Prometheus: {sources}")
    if serves_clients:
        expect(open_ports == {GRPC_PORT},
               f"{where}: NetworkPolicy opens {sorted(open_ports)} to everyone, expected only {GRPC_PORT}")
        expect(prometheus_ports == {METRICS_PORT},
               f"{where}: NetworkPolicy must let Prometheus reach {METRICS_PORT}")


def memory_of(container):
    return container.get("resources", {}).get("limits", {}).get("memory")


def documented_resources():
    """docs/deploy.md's resources table: (manifest, container) -> (cpu, memory)."""
    rows = re.findall(r"^\s*\| `([^`]+)` \| `([^`]+)` \| ([^|]+) \| ([^|]+) \|$",
                      open(path("docs/deploy.md")).read(), re.M)
    return {(f, c): (cpu.strip(), memory.strip()) for f, c, cpu, memory in rows}


def check_conventions():
    """Deployment conventions (docs/deploy.md): both sets of Kubernetes
    manifests (manifest_sets) and the compose services without a profile."""
    documented = documented_resources()
    for set_name, objects, images in manifest_sets():
        check_manifest_conventions(set_name, objects, images, documented)
    check_compose_conventions(documented)


def check_manifest_conventions(set_name, objects, images, documented):
    def kind(name):
        return [d for d in objects if d.get("kind") == name]

    workloads = kind("Deployment") + kind("StatefulSet")
    expect(workloads, f"{set_name}: no workloads")
    for workload in workloads:
        where = f"{set_name}: {workload['kind']} {workload['metadata']['name']}"
        labels = workload["spec"]["template"]["metadata"].get("labels", {})
        pod = workload["spec"]["template"]["spec"]
        serves_clients = labels.get("app.kubernetes.io/name") == "mgserve"
        expect(pod.get("automountServiceAccountToken") is False,
               f"{where}: automountServiceAccountToken must be false")
        check_pod_security(where, pod)
        for container in pod["containers"]:
            name, _, tag = container["image"].partition(":")
            expect(not tag, f"{where}: image {container['image']} carries a tag; "
                   "set it through kustomization.yaml images:")
            pinned = images.get(name, {})
            expect(pinned.get("digest") or pinned.get("newTag") not in (None, "", "latest"),
                   f"{set_name}/kustomization.yaml: images: must pin {name} to a tag other than latest")
            resources = container.get("resources", {})
            for resource in ("cpu", "memory"):
                request = resources.get("requests", {}).get(resource)
                limit = resources.get("limits", {}).get(resource)
                expect(request and request == limit,
                       f"{where}: {resource} request {request} must equal the limit {limit}")
            manifest = f"{set_name}/{workload['_file']}"
            expect(documented.get((manifest, container["name"])) ==
                   (str(resources.get("limits", {}).get("cpu")), memory_of(container)),
                   f"{where}: docs/deploy.md's resources table does not say "
                   f"{resources.get('limits')} for {manifest} {container['name']}")

        def selects(o):
            return o["spec"].get("podSelector", o["spec"].get("selector", {})).get(
                "matchLabels", {}).items() <= labels.items()

        if serves_clients:
            budgets = [b for b in kind("PodDisruptionBudget") if selects(b)]
            expect(len(budgets) == 1 and budgets[0]["spec"].get("maxUnavailable") == 1,
                   f"{where}: needs one PodDisruptionBudget with maxUnavailable: 1")
        policies = [p for p in kind("NetworkPolicy") if selects(p)]
        if expect(len(policies) == 1, f"{where}: needs one NetworkPolicy"):
            check_network_policy(where, policies[0]["spec"], serves_clients)


def check_compose_conventions(documented):
    services = load_yaml_all(path("deploy/compose.yaml"))[0].get("services", {})
    server_limits = services.get("mgserver", {}).get("deploy", {}).get("resources", {}).get("limits", {})
    expect(documented.get(("deploy/compose.yaml", "mgserver")) ==
           (str(server_limits.get("cpus")), server_limits.get("memory")),
           f"docs/deploy.md's resources table does not say {server_limits} for compose.yaml mgserver")
    default = {n: s for n, s in services.items() if not s.get("profiles")}
    for name, service in default.items():
        where = f"compose.yaml {name}"
        limits = service.get("deploy", {}).get("resources", {}).get("limits", {})
        expect(limits.get("cpus") and limits.get("memory"), f"{where}: no cpus and memory limits")
        expect(service.get("cap_drop") == ["ALL"], f"{where}: cap_drop must be [ALL]")
        expect(any(str(o).replace("=", ":") in ("no-new-privileges:true", "no-new-privileges")
                   for o in service.get("security_opt", [])),
               f"{where}: security_opt must hold no-new-privileges:true")
        expect(service.get("healthcheck", {}).get("test"), f"{where}: no healthcheck")
        depends = service.get("depends_on", {})
        if isinstance(depends, list):
            depends = {d: {} for d in depends}
        for other, condition in depends.items():
            expect(condition.get("condition") == "service_healthy",
                   f"{where}: must wait for {other} to be healthy (condition: service_healthy)")
    server_memory = default.get("mgserver", {}).get("deploy", {}).get("resources", {})
    expect(server_memory.get("reservations", {}).get("memory") ==
           server_memory.get("limits", {}).get("memory"),
           "compose.yaml mgserver: memory reservation must equal the limit")
    expect(default.get("prometheus", {}).get("depends_on"),
           "compose.yaml prometheus: must start after mgserver is healthy")


# --------------------------------------------------------- runtime packages
def dependency_closure(roots):
    """Installed packages reachable from ROOTS through Depends/Pre-Depends."""
    status = open("/var/lib/dpkg/status").read().split("\n\n")
    depends, providers = {}, {}
    for stanza in status:
        fields = dict(re.findall(r"^([\w-]+): ?(.*(?:\n .*)*)", stanza, re.M))
        if "install ok installed" not in fields.get("Status", ""):
            continue
        name = fields["Package"]
        relations = ", ".join(fields.get(k, "") for k in ("Depends", "Pre-Depends"))
        depends.setdefault(name, set()).update(
            re.sub(r"[:\s(].*", "", alternative.strip())
            for group in relations.split(",") for alternative in group.split("|")
            if alternative.strip())
        for provided in fields.get("Provides", "").split(","):
            if provided.strip():
                providers.setdefault(re.sub(r"[:\s(].*", "", provided.strip()), set()).add(name)
        providers.setdefault(name, set()).add(name)
    seen, stack = set(), list(roots)
    while stack:
        name = stack.pop()
        for package in providers.get(name, set()):
            if package not in seen:
                seen.add(package)
                stack.extend(depends.get(package, ()))
    return seen


def check_runtime_packages(binaries):
    out = subprocess.run([path("deploy/docker/runtime-packages.sh")] + binaries,
                         capture_output=True, text=True)
    if not expect(out.returncode == 0, "runtime-packages.sh failed: " + out.stderr):
        return
    lines = out.stdout.split()
    expect(lines == sorted(set(lines)), "runtime-packages.sh: output not sorted and unique")
    closure = dependency_closure(package_list())
    for line in lines:
        name, sep, version = line.partition("=")
        expect(sep and version, f"runtime-packages.sh: '{line}' is not PACKAGE=VERSION")
        expect(name in closure, f"runtime package {name} is not a dependency of scripts/packages.txt")
    print(f"{len(lines)} runtime packages from the closure of scripts/packages.txt:")
    print(" ".join(lines))


def main():
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    check, rest = sys.argv[2], sys.argv[3:]
    checks = {"dockerfile": lambda: check_dockerfile(*rest[:1]), "kubernetes": check_kubernetes,
              "compose": check_compose, "promql": check_promql,
              "conventions": check_conventions,
              "live": lambda: check_live(rest[0]),
              "runtime-packages": lambda: check_runtime_packages(rest)}
    if check not in checks:
        print(f"unknown check {check}; one of {sorted(checks)}", file=sys.stderr)
        return 2
    try:
        checks[check]()
    except (KeyError, TypeError, AttributeError, IndexError, ValueError, OSError,
            yaml.YAMLError) as error:
        fail(f"{check}: malformed input: {type(error).__name__}: {error}")
    for problem in problems:
        print("FAIL:", problem)
    print(f"{check}: {'ok' if not problems else f'{len(problems)} problem(s)'}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
