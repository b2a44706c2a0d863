"""Plain HTTP requests to a study server (urllib: no client library between test and
server)."""

import json
import urllib.error
import urllib.request


class NoRedirect(urllib.request.HTTPRedirectHandler):
    def redirect_request(self, *args, **kwargs):
        return None


def request(url: str, *, data: bytes | None = None, content_type="application/json",
            cookie: str | None = None, follow: bool = True):
    """(status, headers, body text) of one request; errors are answers too."""
    req = urllib.request.Request(url, data=data, method="POST" if data is not None else "GET")
    if data is not None:
        req.add_header("Content-Type", content_type)
    if cookie:
        req.add_header("Cookie", cookie)
    opener = urllib.request.build_opener(*(() if follow else (NoRedirect,)))
    try:
        with opener.open(req, timeout=10) as r:
            return r.status, r.headers, r.read().decode("utf-8", "replace")
    except urllib.error.HTTPError as e:
        return e.code, e.headers, e.read().decode("utf-8", "replace")


def start_participant(base: str) -> str:
    """POST /start as a new browser would; the participant id from the redirect."""
    status, headers, _ = request(base + "/start", data=b"", follow=False,
                                 content_type="application/x-www-form-urlencoded")
    assert status == 303, status
    return headers["Location"].rsplit("/", 1)[-1]


def post_answer(base: str, pid: str, item, ranking):
    status, _, body = request(f"{base}/p/{pid}/answer",
                              data=json.dumps({"item": item, "ranking": ranking}).encode())
    return status, json.loads(body)
