"""A minimal client for OpenAI-compatible chat-completions endpoints (standard library only).

Endpoint URL and model come from `VLMConfig` (or the environment, `SP_VLM_URL` and
`SP_VLM_MODEL`); the API key is read from the environment variable named by
`api_key_env` at request time and is never stored on the client, logged, put in an error
message or written anywhere. Rate limits (429), server errors (5xx) and network failures
are retried with exponential backoff.
"""

import base64
import json
import logging
import os
import time
import urllib.error
import urllib.request
from dataclasses import asdict, dataclass

import cv2
import numpy as np

from sp_drake.errors import ConfigError, ImageError, SPError

log = logging.getLogger(__name__)


class VLMError(SPError):
    """The VLM endpoint could not be reached or gave no usable reply."""


@dataclass(frozen=True)
class VLMConfig:
    url: str = ""  # base URL (".../v1") or the full ".../chat/completions" endpoint
    model: str = ""
    api_key_env: str = "SP_VLM_API_KEY"  # name of the variable holding the key, not the key
    timeout_s: float = 60.0
    max_retries: int = 3
    backoff_s: float = 1.0  # first wait; doubles with every retry
    max_tokens: int = 300
    temperature: float = 0.0

    @staticmethod
    def from_env(**overrides) -> "VLMConfig":
        """Fields from `overrides` (None values ignored), else SP_VLM_URL / SP_VLM_MODEL."""
        values = {"url": os.environ.get("SP_VLM_URL", ""),
                  "model": os.environ.get("SP_VLM_MODEL", "")}
        values.update({k: v for k, v in overrides.items() if v is not None})
        return VLMConfig(**values)

    def endpoint(self) -> str:
        if not self.url.startswith(("http://", "https://")):
            raise ConfigError(f"VLM url {self.url!r}: expected an http(s) URL "
                              "(set it in the config or SP_VLM_URL)")
        if not self.model:
            raise ConfigError("VLM model is not set (set it in the config or SP_VLM_MODEL)")
        url = self.url.rstrip("/")
        return url if url.endswith("/chat/completions") else url + "/chat/completions"


def image_data_url(image: np.ndarray) -> str:
    """The RGB image as a base64 PNG data URL."""
    ok, buf = cv2.imencode(".png", cv2.cvtColor(np.asarray(image), cv2.COLOR_RGB2BGR))
    if not ok:
        raise ImageError("could not encode the image as PNG for the VLM request")
    return "data:image/png;base64," + base64.b64encode(buf.tobytes()).decode("ascii")


class ChatClient:
    """Sends one user message (text + image) and returns the reply text. `sleep` is the
    wait between retries (tests pass a stub)."""

    def __init__(self, config: VLMConfig, *, sleep=time.sleep):
        config.endpoint()  # a missing URL or model fails here, not at the first image
        self.config = config
        self._sleep = sleep

    def complete(self, prompt: str, image: np.ndarray) -> str:
        cfg = self.config
        body = json.dumps({
            "model": cfg.model,
            "max_tokens": cfg.max_tokens,
            "temperature": cfg.temperature,
            "messages": [{"role": "user", "content": [
                {"type": "text", "text": prompt},
                {"type": "image_url", "image_url": {"url": image_data_url(image)}}]}],
        }).encode("utf-8")
        reply = self._post(cfg.endpoint(), body)
        try:
            content = reply["choices"][0]["message"]["content"]
        except (KeyError, IndexError, TypeError):
            raise VLMError(f"VLM reply from {cfg.endpoint()} has no choices[0].message.content")
        if isinstance(content, list):  # content parts
            content = "".join(p.get("text", "") for p in content if isinstance(p, dict))
        return str(content or "")

    def _post(self, url: str, body: bytes) -> dict:
        cfg = self.config
        key = os.environ.get(cfg.api_key_env, "")
        headers = {"Content-Type": "application/json"}
        if key:
            headers["Authorization"] = f"Bearer {key}"
        attempt = 0
        while True:
            retry_after = None
            try:
                request = urllib.request.Request(url, data=body, headers=headers, method="POST")
                with urllib.request.urlopen(request, timeout=cfg.timeout_s) as response:
                    return json.loads(response.read().decode("utf-8"))
            except urllib.error.HTTPError as e:
                if e.code != 429 and e.code < 500:
                    raise VLMError(_redact(f"VLM request to {url} failed: HTTP {e.code} "
                                           f"{_snippet(e)}", key)) from None
                problem, retry_after = f"HTTP {e.code}", _retry_after(e)
            except (urllib.error.URLError, TimeoutError, ConnectionError) as e:
                problem = type(e).__name__
            except json.JSONDecodeError:
                raise VLMError(f"VLM reply from {url} is not JSON") from None
            if attempt >= cfg.max_retries:
                raise VLMError(f"VLM request to {url} failed after {attempt + 1} tries "
                               f"(last: {problem})")
            wait = retry_after if retry_after is not None else cfg.backoff_s * 2 ** attempt
            log.warning("VLM request to %s: %s; retrying in %.1f s", url, problem, wait)
            self._sleep(wait)
            attempt += 1

    def describe(self) -> dict:
        """The config for a report: which variable holds the key, never the key."""
        return asdict(self.config)


def _retry_after(error: urllib.error.HTTPError) -> float | None:
    try:
        return min(60.0, max(0.0, float(error.headers.get("Retry-After", ""))))
    except (TypeError, ValueError):
        return None


def _snippet(error: urllib.error.HTTPError) -> str:
    try:
        return error.read(200).decode("utf-8", "replace").strip()
    except OSError:
        return ""


def _redact(text: str, key: str) -> str:
    return text.replace(key, "***") if key else text
