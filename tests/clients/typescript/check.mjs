// Writes generated/calls.ts: one typed call of every operation of
// openapi/openapi.json through openapi-fetch, with the operation's request
// example as its body. `tsc --noEmit` then checks every call (and so every
// example) against the types openapi-typescript generated from the spec.
import { readFileSync, writeFileSync, mkdirSync } from "node:fs";

const spec = JSON.parse(readFileSync(new URL("../../../openapi/openapi.json", import.meta.url)));
const lines = [
  'import createClient from "openapi-fetch";',
  'import type { paths } from "./schema";',
  "",
  'const client = createClient<paths>({ baseUrl: "http://127.0.0.1:8080" });',
  "",
  "export async function callEveryOperation(): Promise<number> {",
  "  let answered = 0;",
];
let count = 0;
for (const [path, item] of Object.entries(spec.paths)) {
  for (const [method, op] of Object.entries(item)) {
    const example = op.requestBody?.content?.["application/json"]?.example;
    const init = example === undefined ? "" : `, { body: ${JSON.stringify(example)} }`;
    lines.push(`  {`);
    lines.push(`    const { data, error } = await client.${method.toUpperCase()}("${path}"${init});`);
    lines.push(`    if (data !== undefined && error === undefined) answered += 1;`);
    lines.push(`  }`);
    count += 1;
  }
}
lines.push("  return answered;", "}", "");
mkdirSync(new URL("./generated/", import.meta.url), { recursive: true });
writeFileSync(new URL("./generated/calls.ts", import.meta.url), lines.join("\n"));
console.log(`typescript client: ${count} operations written`);
