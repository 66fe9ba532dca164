// The HTTP headers the app is served with: one Content-Security-Policy and the few headers that
// keep other sites from framing, opening or embedding it. Used by the Vite config: `npm run
// preview` and the dev server send them; the build puts the policy in a <meta> of index.html and
// writes every header for static servers (dist/_headers for Netlify and Cloudflare Pages,
// dist/nginx-headers.conf for nginx's `include`). docs/security.md explains each line.

/** Directive → sources. Every part of the app is served by its own origin: scripts, workers,
 * WASM, styles, icons, the demo recording. */
export const CONTENT_SECURITY_POLICY: Readonly<Record<string, readonly string[]>> = {
  'default-src': ["'self'"],
  // No inline script, no eval; WebAssembly compiled from the app's own .wasm files.
  'script-src': ["'self'", "'wasm-unsafe-eval'"],
  'worker-src': ["'self'"],
  // Stylesheets only: no <style> element, no style="" attribute (lit-html's styleMap and the
  // widgets set styles through the CSSOM, which the policy does not restrict).
  'style-src': ["'self'"],
  'img-src': ["'self'"],
  'font-src': ["'self'"],
  // The app's own files, and the virtual module (`npm run device`: a WebSocket on this machine).
  'connect-src': ["'self'", 'ws://127.0.0.1:*', 'ws://localhost:*'],
  'manifest-src': ["'self'"],
  'object-src': ["'none'"],
  'frame-src': ["'none'"],
  'base-uri': ["'none'"],
  'form-action': ["'none'"],
  // Delivered as a header only (a <meta> policy cannot hold it): no site may frame the app.
  'frame-ancestors': ["'none'"],
};

/** Directives a <meta http-equiv> policy cannot carry (the browser ignores them there, with a
 * console error). */
const HEADER_ONLY_DIRECTIVES = new Set(['frame-ancestors', 'report-uri', 'report-to', 'sandbox']);

/** The policy as a header value; `extra` adds or replaces directives (the dev server's
 * nonce for Vite's injected styles, the e2e harness's report-uri). */
export function cspHeader(extra: Record<string, readonly string[]> = {}): string {
  return serialise({ ...CONTENT_SECURITY_POLICY, ...extra });
}

/** The policy for a <meta http-equiv="Content-Security-Policy"> in index.html: the same less the
 * directives only a header can carry. It holds on hosts that cannot set headers. */
export function cspMeta(): string {
  return serialise(Object.fromEntries(Object.entries(CONTENT_SECURITY_POLICY).filter(([d]) => !HEADER_ONLY_DIRECTIVES.has(d))));
}

function serialise(policy: Record<string, readonly string[]>): string {
  return Object.entries(policy)
    .map(([directive, sources]) => [directive, ...sources].join(' '))
    .join('; ');
}

/** Every response's headers besides the policy. */
export const OTHER_SECURITY_HEADERS: Readonly<Record<string, string>> = {
  // Another window that opens the app (or that it opens) gets no handle on it.
  'Cross-Origin-Opener-Policy': 'same-origin',
  // Other sites cannot embed the app's files (scripts, WASM, the demo recording) in their pages.
  'Cross-Origin-Resource-Policy': 'same-origin',
  'X-Content-Type-Options': 'nosniff',
  'Referrer-Policy': 'no-referrer',
  // Web Serial (modules) and WebUSB (Update firmware: the bootloader) for this origin only, never
  // for a frame; no other device or sensor API.
  'Permissions-Policy': 'serial=(self), usb=(self), hid=(), bluetooth=(), camera=(), microphone=(), geolocation=()',
};

/** All headers of a response, the policy with `extra` directives. */
export function securityHeaders(extra: Record<string, readonly string[]> = {}): Record<string, string> {
  return { 'Content-Security-Policy': cspHeader(extra), ...OTHER_SECURITY_HEADERS };
}

/** Cache-Control of the service worker's script: browsers check it at every visit, so a new
 * deployment is found at once (the hashed files under assets/ may be cached for good). */
export const SERVICE_WORKER_CACHE_CONTROL = 'no-cache';

/** dist/_headers, the format of Netlify and Cloudflare Pages (`/*` = every path under the site). */
export function headersFile(base: string): string {
  const lines = Object.entries(securityHeaders()).map(([name, value]) => `  ${name}: ${value}`);
  return [`${base}*`, ...lines, `${base}sw.js`, `  Cache-Control: ${SERVICE_WORKER_CACHE_CONTROL}`, ''].join('\n');
}

/** dist/nginx-headers.conf: `add_header` lines for nginx, to `include` in every `location` of the
 * site (nginx drops a server's add_header lines in a location that has its own). */
export function nginxHeadersFile(): string {
  const lines = Object.entries(securityHeaders()).map(([name, value]) => `add_header ${name} "${value}" always;`);
  return ['# Written by `npm run build` from web/security-headers.ts (docs/security.md).', ...lines, ''].join('\n');
}
