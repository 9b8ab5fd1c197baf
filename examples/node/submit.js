#!/usr/bin/env node
// Submits a capture folder to mgserve as a per-pixel job, watches it and
// downloads its maps.
//
//   node examples/node/submit.js --server HOST:PORT --token T \
//       CAPTURE_DIR OUT_DIR [--iterations N]
//
// Needs @grpc/grpc-js, @grpc/proto-loader and protobufjs (the repository's
// package.json; scripts/setup installs them). The API is loaded from proto/
// at run time. Exit codes are mgclient's (client/exit_codes.h).
'use strict';

const fs = require('fs');
const path = require('path');
const crypto = require('crypto');
const grpc = require('@grpc/grpc-js');
const protoLoader = require('@grpc/proto-loader');
const protobuf = require('protobufjs');

const PROTO_DIR = path.join(__dirname, '..', '..', 'proto');
// Decoded from a refusal's grpc-status-details-bin (docs/api.md, Errors).
const DETAIL_PROTOS = ['google/rpc/status.proto', 'google/rpc/error_details.proto'];
const CHUNK_BYTES = 1 << 20;  // as mgclient sends (client/upload.h)
const SUBMIT_TRIES = 5;
const BACKOFF_S = [0.2, 0.5, 1, 2, 5];

const Exit = {
  OK: 0, ERROR: 1, USAGE: 2, UNAVAILABLE: 3, REJECTED: 4, AUTH: 5,
  NOT_FOUND: 6, EXHAUSTED: 7, JOB_FAILED: 8, JOB_CANCELLED: 9,
};
const S = grpc.status;
const EXIT_FOR_CODE = {
  [S.UNAVAILABLE]: Exit.UNAVAILABLE, [S.DEADLINE_EXCEEDED]: Exit.UNAVAILABLE,
  [S.INVALID_ARGUMENT]: Exit.REJECTED, [S.FAILED_PRECONDITION]: Exit.REJECTED,
  [S.OUT_OF_RANGE]: Exit.REJECTED, [S.ALREADY_EXISTS]: Exit.REJECTED,
  [S.UNAUTHENTICATED]: Exit.AUTH, [S.PERMISSION_DENIED]: Exit.AUTH,
  [S.NOT_FOUND]: Exit.NOT_FOUND, [S.RESOURCE_EXHAUSTED]: Exit.EXHAUSTED,
};
// Codes worth retrying when the server sent no RetryInfo (an older server,
// or a proxy in between).
const RETRY_CODES = new Set([S.UNAVAILABLE, S.DEADLINE_EXCEEDED, S.ABORTED]);
const codeName = (code) => Object.keys(S).find((k) => S[k] === code) || code;
const sleep = (s) => new Promise((resolve) => setTimeout(resolve, s * 1000));

const api = grpc.loadPackageDefinition(protoLoader.loadSync(
    'materialgan/v1/materialgan.proto',
    {includeDirs: [PROTO_DIR], keepCase: true, longs: Number, enums: String,
     defaults: true})).materialgan.v1;
const details = DETAIL_PROTOS.every((p) => fs.existsSync(path.join(PROTO_DIR, p)))
    ? protobuf.loadSync(DETAIL_PROTOS.map((p) => path.join(PROTO_DIR, p)))
    : null;

// A non-OK status with its google.rpc details, when the server sent them.
class Refusal extends Error {
  constructor(err) {
    super(err.details || err.message);
    this.code = err.code;
    this.reason = '';
    this.metadata = {};
    this.retryS = null;
    this.fields = [];
    const raw = err.metadata && err.metadata.get('grpc-status-details-bin')[0];
    if (!raw || !details) return;
    const status = details.lookupType('google.rpc.Status').decode(raw);
    for (const any of status.details) {
      const typeName = any.type_url.split('/').pop();
      const detail = details.lookupType(typeName).decode(any.value);
      if (typeName === 'google.rpc.ErrorInfo') {
        this.reason = detail.reason;
        this.metadata = detail.metadata || {};
      } else if (typeName === 'google.rpc.RetryInfo') {
        const d = detail.retryDelay || {};
        this.retryS = Number(d.seconds || 0) + (d.nanos || 0) / 1e9;
      } else if (typeName === 'google.rpc.BadRequest') {
        this.fields = detail.fieldViolations.map((v) => [v.field, v.description]);
      }
    }
  }
  retryable() {
    return this.retryS !== null || (!this.reason && RETRY_CODES.has(this.code));
  }
  describe() {
    let text = `${this.reason || codeName(this.code)} (${codeName(this.code)}): ` +
        this.message;
    for (const k of Object.keys(this.metadata).sort()) text += ` ${k}=${this.metadata[k]}`;
    for (const [field, why] of this.fields) text += `\n  field ${field}: ${why}`;
    return text;
  }
  exitCode() {
    return EXIT_FOR_CODE[this.code] || Exit.ERROR;
  }
}

const isStatus = (err) => err instanceof Refusal || typeof err.code === 'number';
const refusalOf = (err) => (err instanceof Refusal ? err : new Refusal(err));

function uploadOnce(client, auth, header, files) {
  return new Promise((resolve, reject) => {
    const call = client.SubmitJob(auth, {waitForReady: true,
                                         deadline: Date.now() + 120e3},
                                  (err, job) => (err ? reject(err) : resolve(job)));
    const send = async () => {
      const write = (msg) => (call.write(msg) ? null
          : new Promise((r) => call.once('drain', r)));
      await write({header});
      for (const [name, file] of files) {
        const data = fs.readFileSync(file);
        let offset = 0;
        do {
          const piece = data.subarray(offset, offset + CHUNK_BYTES);
          const last = offset + piece.length >= data.length;
          await write({chunk: {name, data: piece, offset, last}});
          offset += piece.length;
        } while (offset < data.length);
      }
      call.end();
    };
    send().catch(reject);
  });
}

// A refusal that says when to retry is retried with the same idempotency
// key, so a job accepted before a lost reply is not submitted twice.
async function submit(client, auth, captureDir, options) {
  const files = fs.readdirSync(captureDir).sort()
      .map((n) => [n, path.join(captureDir, n)])
      .filter(([, p]) => fs.statSync(p).isFile());
  const header = {
    options,
    idempotency_key: 'node-example-' + crypto.randomUUID(),
    label: 'node-example',
    files: files.map(([name, p]) => ({name, size: fs.statSync(p).size})),
  };
  for (let attempt = 1; ; attempt++) {
    try {
      return await uploadOnce(client, auth, header, files);
    } catch (err) {
      const refusal = refusalOf(err);
      if (!refusal.retryable() || attempt === SUBMIT_TRIES) throw refusal;
      const delay = refusal.retryS || BACKOFF_S[attempt - 1];
      console.error(`submit refused, retrying in ${delay} s: ${refusal.describe()}`);
      await sleep(delay);
    }
  }
}

// Follows the job to its end; a broken stream resumes after the last event
// seen (after_seq).
async function watch(client, auth, id, breakAfter) {
  let lastSeq = 0, resumes = 0, failures = 0, state = 'JOB_STATE_UNSPECIFIED';
  for (;;) {
    let read = 0, cut = false;
    const outcome = await new Promise((resolve) => {
      const call = client.WatchJob({id, after_seq: lastSeq}, auth,
                                   {waitForReady: true});
      call.on('data', (event) => {
        // Seen already: a heartbeat repeats the last seq. (Seqs may skip: a
        // finished job's history keeps no PROGRESS.)
        if (cut || event.seq <= lastSeq) return;
        lastSeq = event.seq;
        read++;
        failures = 0;
        if (event.kind === 'STATE') {
          state = event.state;
          console.log('state', state);
        } else if (event.kind === 'WARNING') {
          console.log('warning:', event.message);
        }
        // Cut as a proxy would; ignore what was already buffered.
        if (breakAfter && read === breakAfter) {
          cut = true;
          call.cancel();
        }
      });
      call.on('error', resolve);
      call.on('end', () => resolve(null));
    });
    if (!cut) {
      if (outcome === null) return {state, events: lastSeq, resumes};
      if (!isStatus(outcome)) throw outcome;
      const refusal = new Refusal(outcome);
      if (!refusal.retryable() || failures === BACKOFF_S.length) throw refusal;
      await sleep(refusal.retryS || BACKOFF_S[failures++]);
    }
    resumes++;
  }
}

function safePath(outDir, name) {
  const root = path.resolve(outDir);
  const file = path.resolve(root, name);
  if (path.isAbsolute(name) || !file.startsWith(root + path.sep)) {
    throw new Error(`server sent a file outside OUT_DIR: ${name}`);
  }
  return file;
}

function download(client, auth, id, outDir) {
  return new Promise((resolve, reject) => {
    const open = new Map();
    const written = [];
    const closeAll = () => open.forEach((fd) => fs.closeSync(fd));
    const call = client.DownloadResults({id, final_only: true}, auth);
    call.on('data', (chunk) => {
      try {
        const file = safePath(outDir, chunk.name);
        if (!open.has(file)) {
          fs.mkdirSync(path.dirname(file), {recursive: true});
          open.set(file, fs.openSync(file, 'w'));
        }
        fs.writeSync(open.get(file), chunk.data, 0, chunk.data.length, chunk.offset);
        if (chunk.last) {
          fs.closeSync(open.get(file));
          open.delete(file);
          const size = fs.statSync(file).size;
          if (size !== chunk.size) {
            throw new Error(`${chunk.name}: ${size} bytes, the server said ${chunk.size}`);
          }
          written.push(chunk.name);
        }
      } catch (err) {
        call.cancel();
        closeAll();
        reject(err);
      }
    });
    call.on('error', (err) => { closeAll(); reject(err); });
    call.on('end', () => { closeAll(); resolve(written); });
  });
}

function parseArgs(argv) {
  const args = {token: process.env.MG_TOKEN || '', iterations: 200, resolution: 0,
                breakStreamAfter: 0, positional: []};
  const flags = {'--server': 'server', '--token': 'token', '--iterations': 'iterations',
                 '--resolution': 'resolution', '--break-stream-after': 'breakStreamAfter'};
  for (let i = 0; i < argv.length; i++) {
    if (argv[i] in flags) {
      const key = flags[argv[i]];
      const value = argv[++i];
      if (value === undefined) throw new Error(`${argv[i - 1]} needs a value`);
      args[key] = typeof args[key] === 'number' ? Number(value) : value;
      if (Number.isNaN(args[key])) throw new Error(`${argv[i - 1]}: not a number: ${value}`);
    } else if (argv[i].startsWith('--')) {
      throw new Error(`unknown flag ${argv[i]}`);
    } else {
      args.positional.push(argv[i]);
    }
  }
  if (!args.server || args.positional.length !== 2) {
    throw new Error('usage: submit.js --server HOST:PORT [--token T] [--iterations N] ' +
                    '[--resolution R] [--break-stream-after N] CAPTURE_DIR OUT_DIR');
  }
  [args.captureDir, args.outDir] = args.positional;
  return args;
}

async function main() {
  let args;
  try {
    args = parseArgs(process.argv.slice(2));
  } catch (err) {
    console.error(err.message);
    return Exit.USAGE;
  }
  const auth = new grpc.Metadata();
  if (args.token) auth.set('authorization', 'Bearer ' + args.token);
  const client = new api.MaterialGan(args.server, grpc.credentials.createInsecure());
  const options = {method: 'PERPIXEL', iterations: args.iterations,
                   working_resolution: args.resolution};
  try {
    let job = await submit(client, auth, args.captureDir, options);
    console.log('submitted', job.id);
    const {state, events, resumes} = await watch(client, auth, job.id,
                                                 args.breakStreamAfter);
    job = await new Promise((resolve, reject) => client.GetJob(
        {id: job.id}, auth, (err, j) => (err ? reject(err) : resolve(j))));
    if (state === 'FAILED') {
      console.error(`job FAILED (${job.error_code}): ${job.error}`);
      return Exit.JOB_FAILED;
    }
    if (state === 'CANCELLED') {
      console.error('job CANCELLED');
      return Exit.JOB_CANCELLED;
    }
    const files = await download(client, auth, job.id, args.outDir);
    console.log(`job ${job.id} SUCCEEDED: events to seq ${events}, ${resumes} resumed ` +
                `watches, files ${files.sort().join(' ')}`);
    return Exit.OK;
  } catch (err) {
    if (!isStatus(err)) {
      console.error(err.message);
      return Exit.ERROR;
    }
    const refusal = refusalOf(err);
    console.error('refused:', refusal.describe());
    return refusal.exitCode();
  } finally {
    client.close();
  }
}

main().then((code) => process.exit(code));
