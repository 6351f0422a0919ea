#!/usr/bin/env node
// Generates, from the .lcm files, one C++ header with per type: its JSON Schema (draft 2020-12, as Foxglove's
// JSON encoding wants), a toJson() of the decoded message, and a visitor over the type names, so the viewer's
// channel list is data: a type that exists (e.g. goal_t, once added) is served, one that does not is not.
//   gen_lcm_json.js OUT.hpp FILE.lcm...
// Fails loudly (exit 1, naming file and line) on anything it does not understand, rather than guessing.
'use strict';
const fs = require('fs');
const path = require('path');

const SCALAR = {
  int8_t: 'integer', int16_t: 'integer', int32_t: 'integer', int64_t: 'integer', byte: 'integer',
  float: 'number', double: 'number', string: 'string', boolean: 'boolean',
};

function fail(file, msg) {
  process.stderr.write(`gen_lcm_json: ${file}: ${msg}\n`);
  process.exit(1);
}

/// Parses one .lcm file: {pkg, name, fields: [{type, name, dims: [number|string], comment}], comment}.
function parseLcm(file) {
  const text = fs.readFileSync(file, 'utf8');
  let pkg = null, name = null, comment = [];
  const fields = [];
  const lines = text.split('\n');
  let inStruct = false, pending = '', pendingLine = 0;
  for (let i = 0; i < lines.length; ++i) {
    const raw = lines[i];
    const cpos = raw.indexOf('//');
    const code = (cpos >= 0 ? raw.slice(0, cpos) : raw).trim();
    const com = cpos >= 0 ? raw.slice(cpos + 2).trim() : '';
    if (!inStruct) {
      let m;
      if ((m = code.match(/^package\s+(\w+)\s*;$/))) { pkg = m[1]; continue; }
      if ((m = code.match(/^struct\s+(\w+)\s*\{?$/))) { name = m[1]; inStruct = true; continue; }
      if (com && !code) comment.push(com);
      if (code && code !== '{') fail(file, `line ${i + 1}: unexpected '${code}'`);
      continue;
    }
    if (code === '{') continue;
    if (code === '}') { inStruct = false; continue; }
    if (!code) continue;
    if (!pending) pendingLine = i + 1;
    pending += ' ' + code;
    if (!code.endsWith(';')) continue;
    const stmt = pending.trim().replace(/;$/, '').trim();
    pending = '';
    if (stmt.startsWith('const ')) continue;  // constants are not on the wire
    const m = stmt.match(/^(\w+)\s+(\w+)((?:\s*\[\s*\w+\s*\])*)$/);
    if (!m) fail(file, `line ${pendingLine}: cannot parse '${stmt}'`);
    if (!(m[1] in SCALAR)) fail(file, `line ${pendingLine}: type '${m[1]}' is not a primitive (nested types unsupported)`);
    const dims = [...m[3].matchAll(/\[\s*(\w+)\s*\]/g)].map((d) => (/^\d+$/.test(d[1]) ? Number(d[1]) : d[1]));
    fields.push({ type: m[1], name: m[2], dims, comment: com });
  }
  if (!pkg || !name) fail(file, 'no package or struct');
  if (path.basename(file, '.lcm') !== name) fail(file, `struct ${name} is not named after its file`);
  return { pkg, name, fields, comment: comment.join(' ') };
}

function fieldSchema(f) {
  let s = { type: SCALAR[f.type] };
  for (let k = f.dims.length - 1; k >= 0; --k) {
    const d = f.dims[k];
    s = typeof d === 'number' ? { type: 'array', items: s, minItems: d, maxItems: d } : { type: 'array', items: s };
  }
  if (f.comment) s.description = f.comment;
  return s;
}

function schemaOf(t) {
  const props = {};
  for (const f of t.fields) props[f.name] = fieldSchema(f);
  return {
    $schema: 'https://json-schema.org/draft/2020-12/schema',
    title: `${t.pkg}.${t.name}`,
    description: t.comment,
    type: 'object',
    properties: props,
    required: t.fields.map((f) => f.name),
  };
}

// C++ expression converting element access `e` of type f.type to JSON.
function scalarCpp(f, e) {
  if (f.type === 'boolean') return `nlohmann::json(static_cast<bool>(${e}))`;
  if (f.type === 'byte' || f.type === 'int8_t') return `nlohmann::json(static_cast<int>(${e}))`;
  return `nlohmann::json(${e})`;
}

function fieldCpp(f) {
  if (f.dims.length === 0) return `  j[${JSON.stringify(f.name)}] = ${scalarCpp(f, 'm.' + f.name)};\n`;
  // Nested loops; fixed dims are C arrays, variable ones std::vector (lcm-gen); the count is the dim's value.
  let out = '  {\n';
  const idx = (k) => `i${k}`;
  let access = `m.${f.name}`;
  const open = [];
  for (let k = 0; k < f.dims.length; ++k) {
    const d = f.dims[k];
    const n = typeof d === 'number' ? String(d) : `static_cast<size_t>(m.${d})`;
    open.push({ n, k });
  }
  out += `    nlohmann::json a0 = nlohmann::json::array();\n`;
  let indent = '    ';
  for (let k = 0; k < open.length; ++k) {
    out += `${indent}for (size_t ${idx(k)} = 0; ${idx(k)} < ${open[k].n}; ++${idx(k)}) {\n`;
    indent += '  ';
    access += `[${idx(k)}]`;
    if (k < open.length - 1) out += `${indent}nlohmann::json a${k + 1} = nlohmann::json::array();\n`;
  }
  out += `${indent}a${open.length - 1}.push_back(${scalarCpp(f, access)});\n`;
  for (let k = open.length - 1; k >= 0; --k) {
    indent = indent.slice(2);
    out += `${indent}}\n`;
    if (k > 0) out += `${indent}a${k - 1}.push_back(std::move(a${k}));\n`;
  }
  out += `    j[${JSON.stringify(f.name)}] = std::move(a0);\n  }\n`;
  return out;
}

function main() {
  const [out, ...files] = process.argv.slice(2);
  if (!out || files.length === 0) fail('usage', 'gen_lcm_json.js OUT.hpp FILE.lcm...');
  const types = files.map(parseLcm).sort((a, b) => a.name.localeCompare(b.name));
  let h = '// Generated by processes/viewer/gen_lcm_json.js from lcmtypes/*.lcm at build time. Do not edit.\n';
  h += '#pragma once\n#include <nlohmann/json.hpp>\n#include <string>\n#include <vector>\n\n';
  for (const t of types) h += `#include <${t.pkg}/${t.name}.hpp>\n`;
  for (const t of types) h += `#define COCARRY_VIEWER_HAVE_${t.name.toUpperCase()} 1\n`;
  h += '\nnamespace cocarry::viewer::gen {\n\n';
  h += 'struct TypeInfo {\n  const char* name;         // lcm type name, e.g. "robot_state_t"\n';
  h += '  const char* schema_name;  // e.g. "cocarry.robot_state_t"\n  const char* schema;       // JSON Schema\n};\n\n';
  h += 'inline const std::vector<TypeInfo>& types() {\n  static const std::vector<TypeInfo> t = {\n';
  for (const t of types) {
    const s = JSON.stringify(schemaOf(t));
    h += `      {"${t.name}", "${t.pkg}.${t.name}", R"json(${s})json"},\n`;
  }
  h += '  };\n  return t;\n}\n\n';
  for (const t of types) {
    h += `inline nlohmann::json toJson(const ${t.pkg}::${t.name}& m) {\n  nlohmann::json j = nlohmann::json::object();\n`;
    for (const f of t.fields) h += fieldCpp(f);
    h += '  return j;\n}\n\n';
  }
  h += '/// Calls f(static_cast<T*>(nullptr)) for the type named `name`; returns false if there is none.\n';
  h += 'template <class F>\nbool visitType(const std::string& name, F&& f) {\n';
  for (const t of types) h += `  if (name == "${t.name}") { f(static_cast<${t.pkg}::${t.name}*>(nullptr)); return true; }\n`;
  h += '  return false;\n}\n\n}  // namespace cocarry::viewer::gen\n';
  fs.mkdirSync(path.dirname(out), { recursive: true });
  // Written only when changed, so an unchanged schema set does not rebuild the viewer.
  if (!fs.existsSync(out) || fs.readFileSync(out, 'utf8') !== h) fs.writeFileSync(out, h);
}

main();
