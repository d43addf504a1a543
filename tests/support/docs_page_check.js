// Opens rtfgo-server's /docs in headless Chromium (playwright-core driving the
// system's chromium) and prints one JSON line: the rendered API title, whether an
// operation is listed, console errors, failed requests and any request that left
// the server (the page must load nothing from another host).
// Usage: node docs_page_check.js BASE_URL CHROMIUM_PATH
"use strict";
const { chromium } = require("playwright-core");

async function main() {
  const [base, executablePath] = process.argv.slice(2);
  const origin = new URL(base).origin;
  const browser = await chromium.launch({ executablePath, args: ["--no-sandbox", "--disable-gpu"] });
  const page = await browser.newPage();
  const consoleErrors = [], failed = [], external = [];
  page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });
  page.on("pageerror", (e) => consoleErrors.push(String(e)));
  page.on("requestfailed", (r) => failed.push(r.url()));
  await page.route("**/*", (route) => {
    const url = route.request().url();
    if (url.startsWith(origin + "/") || url.startsWith("data:") || url.startsWith("blob:")) return route.continue();
    external.push(url);
    return route.abort();
  });
  await page.goto(base + "/docs", { waitUntil: "networkidle", timeout: 60000 });
  // Redoc renders the info title as the page's h1 and each operation as an h2.
  await page.waitForSelector("h1", { timeout: 60000 });
  const title = (await page.textContent("h1")) || "";
  const operations = await page.$$eval("h2", (hs) => hs.map((h) => h.textContent));
  console.log(JSON.stringify({ title, operations, consoleErrors, failed, external }));
  await browser.close();
}

main().catch((e) => {
  console.log(JSON.stringify({ fatal: String(e) }));
  process.exit(1);
});
