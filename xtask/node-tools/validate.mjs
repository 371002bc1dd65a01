// The Khronos glTF-Validator on files: one JSON line per file with its issue counts and
// every message code (with severity: 0 error, 1 warning, 2 info, 3 hint) and count.
// Usage: node validate.mjs FILE...   (cargo xtask test installs the validator: npm ci)
import { readFile } from 'node:fs/promises';
import { createRequire } from 'node:module';
import { dirname, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

// The validator from $TBN_NODE_TOOLS (a node_modules folder) when set, else from beside
// this script.
const base = process.env.TBN_NODE_TOOLS
  ? pathToFileURL(resolve(process.env.TBN_NODE_TOOLS, '..') + '/').href
  : import.meta.url;
const validator = createRequire(base)('gltf-validator');

for (const file of process.argv.slice(2)) {
  const bytes = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(bytes, {
    uri: file,
    maxIssues: 0,
    externalResourceFunction: async (uri) =>
      new Uint8Array(await readFile(resolve(dirname(file), decodeURIComponent(uri)))),
  });
  const codes = {};
  for (const m of report.issues.messages) {
    const key = `${m.severity}:${m.code}`;
    codes[key] = (codes[key] ?? 0) + 1;
  }
  console.log(JSON.stringify({
    file,
    errors: report.issues.numErrors,
    warnings: report.issues.numWarnings,
    infos: report.issues.numInfos,
    codes,
  }));
}
