"""The study's web server (Flask): the participant pages, the answer endpoint, the media
and a token-protected admin view.

Safety: only the participant's own assigned items can be answered, each with a
permutation of that item's letters (anything else: 400 with the reason, nothing stored);
media are served from the study's own list of files, never from a path in the URL;
requests are capped at `MAX_REQUEST_BYTES`; /admin needs the token printed at start. The
participant routes read items.json only: the key (which method is which letter) is read by
the admin view alone.
"""

import hmac
import secrets

from flask import Flask, abort, jsonify, make_response, redirect, render_template_string, \
    request, send_file
from werkzeug.exceptions import HTTPException
from werkzeug.serving import make_server

from sp_drake.study import DEFAULT_HOST, DEFAULT_PORT, pages
from sp_drake.study.layout import Study, load_study
from sp_drake.study.store import AnswerError, Store


MAX_REQUEST_BYTES = 16 * 1024  # an answer is ~100 bytes
COOKIE = "sp_study_participant"


def check_ranking(study: Study, item_id, ranking) -> tuple[str, ...]:
    """The ranking as a tuple of letters, or AnswerError saying what is wrong with it."""
    item = study.items.get(item_id) if isinstance(item_id, str) else None
    if item is None:
        raise AnswerError(f"unknown item {item_id!r}")
    if not isinstance(ranking, list) or not all(isinstance(c, str) for c in ranking):
        raise AnswerError("ranking must be a list of candidate letters, most preferred first")
    if len(set(ranking)) != len(ranking):
        raise AnswerError(f"ranking {ranking} names a candidate twice")
    if sorted(ranking) != sorted(item.candidates):
        raise AnswerError(f"ranking {ranking} must order exactly the candidates "
                          f"{list(item.candidates)} of item {item_id}")
    return tuple(ranking)


def create_app(root, *, token: str) -> Flask:
    study = load_study(root)
    store = Store(study)
    app = Flask(__name__)
    app.config["MAX_CONTENT_LENGTH"] = MAX_REQUEST_BYTES

    def page(template: str, **values):
        return render_template_string(template, style=pages.STYLE, **values)

    def participant_url(pid: str) -> str:
        return f"/p/{pid}"

    def known_cookie() -> str | None:
        pid = request.cookies.get(COOKIE)
        return pid if pid and store.assigned(pid) else None

    @app.errorhandler(HTTPException)
    def http_error(e: HTTPException):
        if request.path.endswith("/answer") or e.code == 413:
            message = (f"request larger than {MAX_REQUEST_BYTES} bytes" if e.code == 413
                       else e.description)
            return jsonify(error=message), e.code
        return e

    @app.get("/")
    def intro():
        pid = known_cookie()
        if pid:
            return redirect(participant_url(pid))
        return page(pages.INTRO, n=study.per_participant)

    @app.post("/start")
    def start():
        pid = known_cookie() or store.start_participant()
        response = redirect(participant_url(pid), code=303)
        response.set_cookie(COOKIE, pid, max_age=365 * 24 * 3600, httponly=True,
                            samesite="Lax")
        return response

    @app.get("/p/<pid>")
    def rank(pid: str):
        assigned = store.assigned(pid)
        if assigned is None:
            abort(404)
        answered = store.answered(pid)
        todo = [item for item in assigned if item not in answered]
        if not todo:
            return page(pages.DONE, n=len(assigned))
        done = len(assigned) - len(todo)
        response = make_response(page(
            pages.RANK, item=study.items[todo[0]], done=done, total=len(assigned),
            percent=round(100 * done / len(assigned)), answer_url=f"/p/{pid}/answer"))
        response.headers["Cache-Control"] = "no-store"
        return response

    @app.post("/p/<pid>/answer")
    def answer(pid: str):
        if store.assigned(pid) is None:
            return jsonify(error="unknown participant"), 404
        body = request.get_json(silent=True) if request.is_json else None
        if not isinstance(body, dict):
            return jsonify(error='expected a JSON object {"item": ..., "ranking": [...]}'), 400
        try:
            ranking = check_ranking(study, body.get("item"), body.get("ranking"))
            stored = store.add_answer(pid, body["item"], ranking)
        except AnswerError as e:
            return jsonify(error=str(e)), 400
        return jsonify(stored=stored, next=participant_url(pid))

    @app.get("/media/<item_id>/<name>")
    def media(item_id: str, name: str):
        path = study.media_path(item_id, name)
        if path is None or not path.is_file():
            abort(404)
        return send_file(path, mimetype="image/jpeg", max_age=3600)

    def require_token():
        given = request.args.get("token", "")
        if not hmac.compare_digest(given.encode(), token.encode()):
            abort(403, "the admin view needs the token printed when the server started")

    @app.get("/admin")
    def admin():
        from sp_drake.study.results import compute, markdown

        require_token()
        return page(pages.ADMIN, progress=store.progress(), token=token,
                    results=markdown(compute(study.root)))

    @app.get("/admin/answers.csv")
    def admin_csv():
        from sp_drake.study.results import answers_csv

        require_token()
        response = make_response(answers_csv(study.root))
        response.headers["Content-Type"] = "text/csv; charset=utf-8"
        response.headers["Content-Disposition"] = "attachment; filename=answers.csv"
        return response

    return app


class StudyServer:
    """The app on a threaded WSGI server; `url` and `token` once constructed (port 0 picks
    a free port)."""

    def __init__(self, root, *, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                 token: str | None = None):
        self.token = token or secrets.token_urlsafe(16)
        self.app = create_app(root, token=self.token)
        self.server = make_server(host, port, self.app, threaded=True)
        self.host = host
        self.port = self.server.server_port
        self.url = f"http://{host}:{self.port}"

    def serve_forever(self) -> None:
        self.server.serve_forever(poll_interval=0.1)  # shutdown() waits up to one interval

    def shutdown(self) -> None:
        self.server.shutdown()
        self.server.server_close()
