// Copies the browser files of the npm dependencies into vendor/ (gitignored), which the
// dashboard loads through its import map: no bundler, no build step at run time.
// Run by `npm ci` (postinstall) and by deploy/setup.sh; idempotent.
import { copyFileSync, mkdirSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

const web = dirname(dirname(fileURLToPath(import.meta.url)));
const modules = join(web, "node_modules");
const vendor = join(web, "vendor");

// [from under node_modules, to under vendor]
const files = [
  ["three/build/three.module.js", "three/three.module.js"],
  ["three/build/three.core.js", "three/three.core.js"],
  ["three/examples/jsm/controls/OrbitControls.js", "three/addons/controls/OrbitControls.js"],
  ["three/LICENSE", "three/LICENSE"],
  ["uplot/dist/uPlot.esm.js", "uplot/uPlot.esm.js"],
  ["uplot/dist/uPlot.min.css", "uplot/uPlot.min.css"],
  ["uplot/LICENSE", "uplot/LICENSE"],
];

rmSync(vendor, { recursive: true, force: true });
const versions = {};
for (const [from, to] of files) {
  const target = join(vendor, to);
  mkdirSync(dirname(target), { recursive: true });
  try {
    copyFileSync(join(modules, from), target);
  } catch (e) {
    console.error(`vendor: cannot copy node_modules/${from}: ${e.message}`);
    process.exit(1);
  }
  const pkg = from.split("/")[0];
  versions[pkg] ??= JSON.parse(readFileSync(join(modules, pkg, "package.json"), "utf8")).version;
}
writeFileSync(join(vendor, "versions.json"), JSON.stringify(versions, null, 2) + "\n");
console.log(`vendor: ${files.length} files into vendor/ (${Object.entries(versions).map(([k, v]) => k + " " + v).join(", ")})`);
