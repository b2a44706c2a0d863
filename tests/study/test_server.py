"""The study server over real HTTP on 127.0.0.1: what it accepts, what it refuses, and
that nothing a participant can fetch names a method."""

import json

import pytest

from sp_drake.perception.methods import METHOD_NAMES
from sp_drake.study.layout import KEY_FILE
from sp_drake.study.server import MAX_REQUEST_BYTES
from sp_drake.study.store import Store
from tests.study.conftest import METHODS
from tests.study.web_client import post_answer, request, start_participant


def stored(study) -> list:
    return Store(study).answers()


def test_binds_loopback_by_default(server):
    assert server.host == "127.0.0.1" and server.url.startswith("http://127.0.0.1:")


def test_a_participant_ranks_their_items_and_is_done(server, tiny_study):
    pid = start_participant(server.url)
    items = Store(tiny_study).assigned(pid)
    assert len(items) == tiny_study.per_participant == len(set(items))
    for n, item in enumerate(items):
        status, _, html = request(f"{server.url}/p/{pid}")
        assert status == 200 and f"Photo {n + 1} of {len(items)}" in html
        assert f"/media/{item}/A.jpg" in html  # the next unanswered item, in order
        status, reply = post_answer(server.url, pid, item, ["C", "A", "B"])
        assert status == 200 and reply == {"stored": True, "next": f"/p/{pid}"}
    status, _, html = request(f"{server.url}/p/{pid}")
    assert status == 200 and 'id="done"' in html
    assert '.cand[aria-pressed="true"]' in html and ".progress > div" in html  # CSS unescaped
    answers = stored(tiny_study)
    assert [(a.item, a.ranking) for a in answers] == [(i, ("C", "A", "B")) for i in items]


@pytest.mark.parametrize("body, message", [
    ({"ranking": ["A", "B", "C"]}, "unknown item"),
    ({"item": "i9999", "ranking": ["A", "B", "C"]}, "unknown item"),
    ({"item": "ITEM", "ranking": ["A", "A", "B"]}, "names a candidate twice"),
    ({"item": "ITEM", "ranking": ["A", "B"]}, "exactly the candidates"),
    ({"item": "ITEM", "ranking": ["A", "B", "C", "D"]}, "exactly the candidates"),
    ({"item": "ITEM", "ranking": ["A", "B", "Z"]}, "exactly the candidates"),
    ({"item": "ITEM", "ranking": "ABC"}, "list of candidate letters"),
    ({"item": "ITEM", "ranking": [1, 2, 3]}, "list of candidate letters"),
    ([1, 2], "expected a JSON object"),
])
def test_malformed_rankings_are_refused_and_nothing_is_stored(server, tiny_study, body,
                                                              message):
    pid = start_participant(server.url)
    item = Store(tiny_study).assigned(pid)[0]
    if isinstance(body, dict) and body.get("item") == "ITEM":
        body["item"] = item
    status, _, text = request(f"{server.url}/p/{pid}/answer", data=json.dumps(body).encode())
    assert status == 400 and message in json.loads(text)["error"]
    assert stored(tiny_study) == []


def test_not_json_and_not_my_item_are_refused(server, tiny_study):
    pid = start_participant(server.url)
    other = start_participant(server.url)
    store = Store(tiny_study)
    status, _, text = request(f"{server.url}/p/{pid}/answer", data=b"item=i0001",
                              content_type="application/x-www-form-urlencoded")
    assert status == 400 and "JSON object" in text
    status, _, text = request(f"{server.url}/p/{pid}/answer", data=b"{not json")
    assert status == 400
    not_mine = next(i for i in tiny_study.items if i not in store.assigned(pid))
    status, reply = post_answer(server.url, pid, not_mine, ["A", "B", "C"])
    assert status == 400 and "not one of this participant's items" in reply["error"]
    status, reply = post_answer(server.url, "no-such-participant", not_mine, ["A", "B", "C"])
    assert status == 404
    assert stored(tiny_study) == [] and store.assigned(other)


def test_an_answer_is_final_but_a_resent_one_is_harmless(server, tiny_study):
    pid = start_participant(server.url)
    item = Store(tiny_study).assigned(pid)[0]
    assert post_answer(server.url, pid, item, ["B", "C", "A"]) == (
        200, {"stored": True, "next": f"/p/{pid}"})
    assert post_answer(server.url, pid, item, ["B", "C", "A"])[1]["stored"] is False
    status, reply = post_answer(server.url, pid, item, ["A", "B", "C"])
    assert status == 400 and "already answered" in reply["error"]
    assert [a.ranking for a in stored(tiny_study)] == [("B", "C", "A")]


def test_oversize_request_is_refused(server, tiny_study):
    pid = start_participant(server.url)
    item = Store(tiny_study).assigned(pid)[0]
    body = json.dumps({"item": item, "ranking": ["A", "B", "C"],
                       "padding": "x" * MAX_REQUEST_BYTES}).encode()
    status, _, text = request(f"{server.url}/p/{pid}/answer", data=body)
    assert status == 413 and "larger than" in json.loads(text)["error"]
    assert stored(tiny_study) == []


@pytest.mark.parametrize("path", [
    "/media/i0001/../../key.json", "/media/i0001/..%2F..%2Fkey.json",
    "/media/..%2Fkey.json/x", "/media/i0001/%2e%2e%2f%2e%2e%2fkey.json",
    "/media/i0001/key.json", "/media/i0001/image.png", "/media/i9999/image.jpg",
    "/key.json", "/items.json", "/answers.sqlite",
])
def test_no_path_reaches_outside_the_study_media(server, path):
    status, _, body = request(server.url + path)
    assert status == 404
    assert not any(m in body for m in METHODS)


def test_media_are_served(server, tiny_study):
    status, headers, _ = request(f"{server.url}/media/i0001/B.jpg")
    assert status == 200 and headers["Content-Type"] == "image/jpeg"


def test_admin_needs_the_token(server, tiny_study):
    for path in ("/admin", "/admin?token=wrong", "/admin/answers.csv",
                 f"/admin/answers.csv?token={server.token[:-1]}"):
        status, _, body = request(server.url + path)
        assert status == 403 and not any(m in body for m in METHODS)
    pid = start_participant(server.url)
    item = Store(tiny_study).assigned(pid)[0]
    post_answer(server.url, pid, item, ["A", "B", "C"])
    status, _, html = request(f"{server.url}/admin?token={server.token}")
    assert status == 200 and "answers: 1" in html and all(m in html for m in METHODS)
    status, _, text = request(f"{server.url}/admin/answers.csv?token={server.token}")
    key = json.loads((tiny_study.root / KEY_FILE).read_text())
    assert status == 200 and text.splitlines()[1].endswith(
        ",".join(key["items"][item]["candidates"][c] for c in "ABC"))


def test_no_method_name_in_anything_a_participant_sees(server, tiny_study):
    pages = [request(server.url + "/")[2]]
    pid = start_participant(server.url)
    for item in Store(tiny_study).assigned(pid):
        pages.append(request(f"{server.url}/p/{pid}")[2])
        post_answer(server.url, pid, item, ["A", "B", "C"])
    pages.append(request(f"{server.url}/p/{pid}")[2])
    names = [p.name for p in (tiny_study.root / "media").rglob("*")]
    for text in pages + names + [(tiny_study.root / "items.json").read_text()]:
        assert not any(m in text.lower() for m in METHODS + list(METHOD_NAMES)), text[:200]


def test_the_same_browser_takes_part_once(server):
    status, headers, _ = request(server.url + "/start", data=b"", follow=False,
                                 content_type="application/x-www-form-urlencoded")
    cookie = headers["Set-Cookie"].split(";")[0]
    first = headers["Location"]
    status, headers, _ = request(server.url + "/start", data=b"", follow=False, cookie=cookie,
                                 content_type="application/x-www-form-urlencoded")
    assert headers["Location"] == first
    status, headers, _ = request(server.url + "/", follow=False, cookie=cookie)
    assert status == 302 and headers["Location"] == first
