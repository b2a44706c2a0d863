"""VLM baseline: the paper's prompts, the reply parser, and the chat client against a local
HTTP server the test starts on 127.0.0.1 (answers a fixed list of replies, then stops)."""

import base64
import contextlib
import http.server
import json
import logging
import threading

import cv2
import numpy as np
import pytest

from sp_drake.errors import ConfigError
from sp_drake.evaluation import evaluate
from sp_drake.perception.methods import make_method
from sp_drake.perception.vlm_client import ChatClient, VLMConfig, VLMError
from sp_drake.perception.vlm_prompts import (GPT4V_PROMPT, LLAVA_PROMPT, boxes_to_mask,
                                             make_prompt, parse_boxes)
from sp_drake.report import write_report

KEY = "sk-test-7f3a9c1e5d"  # a fake key; it must never leave the request header


# --- prompts and parser ---------------------------------------------------------------------

def test_prompts_are_the_papers_with_the_category_filled_in():
    assert LLAVA_PROMPT.startswith("You are a smart assistive robot tasked with cleaning")
    assert LLAVA_PROMPT.endswith("normalized coordinates to place the <object_category>")
    assert "[min x, min y, max x, max y]" in GPT4V_PROMPT
    assert "respond only with 'NONE'" in GPT4V_PROMPT
    assert GPT4V_PROMPT.endswith("do not include any other text in your response.")
    gpt = make_prompt("gpt4v", "Alarm  Clock")
    assert gpt.count("alarm clock") == 2 and "<object_type>" not in gpt
    assert make_prompt("llava", "vase").endswith("to place the vase")
    with pytest.raises(ConfigError, match="prompt"):
        make_prompt("gpt5", "vase")


@pytest.mark.parametrize("reply, boxes", [
    ("[0.1, 0.2, 0.5, 0.6]", [(0.1, 0.2, 0.5, 0.6)]),
    ("[0.1,0.2,0.5,0.6]\n[0.6, 0.6, 0.9, 1.0]", [(0.1, 0.2, 0.5, 0.6), (0.6, 0.6, 0.9, 1.0)]),
    ("NONE", []),
    ("'NONE'", []),
    ("I cannot help with that.", []),
    ("", []),
    ("Sure! Here they are:\n1. [0.25, 0.5, 0.75, 0.9] (the table)\nHope this helps",
     [(0.25, 0.5, 0.75, 0.9)]),
    ("[-0.2, 0.1, 1.4, 0.5]", [(0.0, 0.1, 1.0, 0.5)]),  # clipped
    ("[0.8, 0.9, 0.2, 0.3]", [(0.2, 0.3, 0.8, 0.9)]),  # corners ordered
    ("[0.1, 0.2, 0.5]\n[a, b, c, d]\n[0.1, 0.2, 0.5, 0.6", []),  # malformed lines skipped
    ("[0.1, 0.2, 0.5]\n[0.3, 0.3, 0.4, 0.4]", [(0.3, 0.3, 0.4, 0.4)]),
    ("[1.2, 0.1, 1.5, 0.5]", []),  # zero width after clipping
    ("(0.1, 0.1, 0.2, 0.2)  [.5, .5, 1, 1e0]", [(0.1, 0.1, 0.2, 0.2), (0.5, 0.5, 1.0, 1.0)]),
])
def test_parse_boxes(reply, boxes):
    assert parse_boxes(reply) == boxes


def test_boxes_to_mask_covers_every_touched_pixel():
    mask = boxes_to_mask([(0.1, 0.2, 0.5, 0.6), (0.95, 0.95, 1.0, 1.0)], (10, 20))
    expected = np.zeros((10, 20), bool)
    expected[2:6, 2:10] = True
    expected[9:, 19:] = True
    assert np.array_equal(mask, expected)
    assert boxes_to_mask([(0.0, 0.0, 0.01, 0.01)], (10, 20)).sum() == 1


# --- client against a local server ----------------------------------------------------------

@contextlib.contextmanager
def local_server(replies):
    """An OpenAI-compatible endpoint on 127.0.0.1 answering `replies` in order: each is
    (status, body dict) or (status, body dict, headers). Requests beyond them get 410; the
    server stops when the block ends."""
    seen = []

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_POST(self):
            length = int(self.headers.get("Content-Length", 0))
            seen.append({"path": self.path, "headers": dict(self.headers),
                         "body": json.loads(self.rfile.read(length))})
            status, body, *extra = replies[len(seen) - 1] if len(seen) <= len(replies) \
                else (410, {"error": "no more replies"})
            data = json.dumps(body).encode()
            self.send_response(status)
            for k, v in (extra[0] if extra else {}).items():
                self.send_header(k, v)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(data)))
            self.end_headers()
            self.wfile.write(data)

        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, args=(0.05,), daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/v1", seen
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)


def _chat(text):
    return 200, {"choices": [{"message": {"role": "assistant", "content": text}}]}


@pytest.fixture(autouse=True)
def no_proxy(monkeypatch):
    for var in ("http_proxy", "https_proxy", "HTTP_PROXY", "HTTPS_PROXY", "ALL_PROXY",
                "all_proxy"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("SP_VLM_API_KEY", KEY)


def _image():
    image = np.zeros((40, 60, 3), np.uint8)
    image[..., 0] = 200  # red, so a BGR mix-up would show
    image[10:20, 10:30] = (10, 220, 30)
    return image


def test_client_sends_prompt_image_and_key_and_returns_the_reply():
    with local_server([_chat("[0.1, 0.2, 0.3, 0.4]")]) as (url, seen):
        client = ChatClient(VLMConfig(url=url, model="llava-test", timeout_s=5))
        assert client.complete("where?", _image()) == "[0.1, 0.2, 0.3, 0.4]"
    (request,) = seen
    assert request["path"] == "/v1/chat/completions"
    assert request["headers"]["Authorization"] == f"Bearer {KEY}"
    body = request["body"]
    assert body["model"] == "llava-test"
    text, picture = body["messages"][0]["content"]
    assert text == {"type": "text", "text": "where?"}
    prefix = "data:image/png;base64,"
    assert picture["image_url"]["url"].startswith(prefix)
    png = base64.b64decode(picture["image_url"]["url"][len(prefix):])
    decoded = cv2.cvtColor(cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR),
                           cv2.COLOR_BGR2RGB)
    assert np.array_equal(decoded, _image())


def test_client_retries_server_errors_and_rate_limits_with_backoff(caplog):
    waits = []
    replies = [(500, {"error": f"boom {KEY}"}), (429, {"error": "slow down"}, {"Retry-After": "7"}),
               _chat("NONE")]
    with caplog.at_level(logging.DEBUG), local_server(replies) as (url, seen):
        client = ChatClient(VLMConfig(url=url, model="m", backoff_s=0.5), sleep=waits.append)
        assert client.complete("p", _image()) == "NONE"
    assert len(seen) == 3 and waits == [0.5, 7.0]
    assert "HTTP 500" in caplog.text and KEY not in caplog.text


def test_client_gives_up_with_a_clear_error():
    with local_server([(503, {})] * 3) as (url, seen):
        client = ChatClient(VLMConfig(url=url, model="m", max_retries=2), sleep=lambda s: None)
        with pytest.raises(VLMError, match="after 3 tries"):
            client.complete("p", _image())
    assert len(seen) == 3
    with local_server([(401, {"error": f"bad key {KEY}"})]) as (url, seen):
        client = ChatClient(VLMConfig(url=url, model="m"), sleep=lambda s: None)
        with pytest.raises(VLMError, match="HTTP 401") as info:
            client.complete("p", _image())
    assert len(seen) == 1 and KEY not in str(info.value)  # no retry, key redacted
    with local_server([(200, {"choices": []})]) as (url, seen):
        with pytest.raises(VLMError, match="content"):
            ChatClient(VLMConfig(url=url, model="m")).complete("p", _image())


def test_config_comes_from_the_environment_and_is_checked(monkeypatch):
    monkeypatch.setenv("SP_VLM_URL", "http://127.0.0.1:9/v1/")
    monkeypatch.setenv("SP_VLM_MODEL", "env-model")
    config = VLMConfig.from_env(model="flag-model", url=None)
    assert (config.url, config.model) == ("http://127.0.0.1:9/v1/", "flag-model")
    assert config.endpoint() == "http://127.0.0.1:9/v1/chat/completions"
    with pytest.raises(ConfigError, match="url"):
        VLMConfig(url="", model="m").endpoint()
    with pytest.raises(ConfigError, match="model"):
        VLMConfig(url="http://x", model="").endpoint()
    monkeypatch.delenv("SP_VLM_URL")
    with pytest.raises(ConfigError, match="SP_VLM_URL"):
        make_method("vlm", model="m")


def test_vlm_method_end_to_end_and_the_key_stays_out_of_reports(tmp_path, caplog):
    from tests.test_evaluation import make_sample

    samples = [make_sample("a", "book"), make_sample("b", "vase")]
    replies = [_chat("[0.0, 0.0, 0.5, 0.5]"), _chat("Sorry, NONE")]
    with caplog.at_level(logging.DEBUG), local_server(replies) as (url, seen):
        method = make_method("vlm", url=url, model="gpt-test", prompt="llava")
        prob = method.predict(samples[0].rgb, "book")
        assert prob.dtype == np.float32 and prob[:10, :10].all() and not prob[30:, 30:].any()
        assert not method.predict(samples[1].rgb, "vase").any()
    assert seen[0]["body"]["messages"][0]["content"][0]["text"].endswith("place the book")
    with local_server([_chat("[0.2, 0.2, 0.8, 0.8]")] * 2) as (url, seen):
        method = make_method("vlm", url=url, model="gpt-test")
        paths = write_report(evaluate(method, samples), tmp_path, config=method.config())
    assert method.config()["api_key_env"] == "SP_VLM_API_KEY"
    for path in paths.values():
        assert KEY.encode() not in path.read_bytes()
    assert KEY not in caplog.text
