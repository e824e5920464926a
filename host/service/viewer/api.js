// The service's API from the page: fetch() to this page's own origin, with the bearer token
// when the service has one (asked once, kept in the tab's sessionStorage; a 401 asks again).

const $ = (id) => document.getElementById(id);

let token = sessionStorage.getItem("vkpick-token") || "";
let tokenWaiters = [];

export const hasToken = () => token !== "";

export class ApiError extends Error {
  constructor(status, body) {
    const e = body && body.error ? body.error : { code: String(status), message: "HTTP " + status };
    super(e.code + ": " + e.message);
    this.status = status;
    this.code = e.code;
  }
}

function askToken(message) {
  $("token-form").hidden = false;
  $("token-error").textContent = message || "";
  $("token").focus();
  return new Promise((resolve) => tokenWaiters.push(resolve));
}

$("token-form").addEventListener("submit", (ev) => {
  ev.preventDefault();
  token = $("token").value;
  sessionStorage.setItem("vkpick-token", token);
  $("token-form").hidden = true;
  const waiters = tokenWaiters;
  tokenWaiters = [];
  waiters.forEach((w) => w());
});

export async function api(path, options = {}) {
  for (;;) {
    const headers = Object.assign({}, options.headers || {});
    if (token) headers["Authorization"] = "Bearer " + token;
    const res = await fetch(path, Object.assign({}, options, { headers }));
    if (res.status === 401) {
      await askToken(token ? "that token was refused" : "");
      continue;
    }
    if (!res.ok) {
      let body = null;
      try { body = await res.json(); } catch (e) { /* not JSON */ }
      throw new ApiError(res.status, body);
    }
    return res;
  }
}

export async function apiJson(path, options) {
  return (await api(path, options)).json();
}

// A JSON request with a body (POST, PUT).
export function send(method, path, body) {
  return apiJson(path, { method, headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
}
