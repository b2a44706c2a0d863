"""`make_method`: an SP method from its command-line name and options."""

from sp_drake.errors import ConfigError
from sp_drake.perception.detector import SegmentationDetector, realism_preset
from sp_drake.perception.oracle import OracleMethod
from sp_drake.perception.prior_detector import PriorDetectorMethod
from sp_drake.perception.sanity_baselines import CenterMethod, RandomMethod
from sp_drake.perception.vlm import VLMMethod
from sp_drake.perception.vlm_client import ChatClient, VLMConfig

METHOD_NAMES = ("oracle", "random", "center", "prior-detector", "vlm", "clip-unet")


def make_method(name: str, **options):
    """Build method `name`. Options per method:
    random: seed, blobs, coverage; center: size;
    prior-detector: detector ("perfect" | "realistic" preset, or a Detector), seed (of the
    simulated detector), keep ("all" | "largest"), min_score;
    vlm: prompt ("gpt4v" | "llava"), url, model, api_key_env, timeout_s, max_retries,
    backoff_s, max_tokens, temperature (unset url/model come from SP_VLM_URL/SP_VLM_MODEL);
    clip-unet: checkpoint (a saved model folder; None = the shipped model), precision."""
    try:
        if name == "oracle":
            return OracleMethod(**options)
        elif name == "random":
            return RandomMethod(**options)
        elif name == "center":
            return CenterMethod(**options)
        elif name == "prior-detector":
            detector = options.pop("detector", "perfect")
            seed = options.pop("seed", 0)
            if isinstance(detector, str):
                detector = SegmentationDetector(realism_preset(detector), seed=seed)
            return PriorDetectorMethod(detector=detector, **options)
        elif name == "clip-unet":
            from sp_drake.perception.placer import SemanticPlacer

            return SemanticPlacer.load(options.pop("checkpoint", None), **options)
        elif name == "vlm":
            prompt = options.pop("prompt", "gpt4v")
            return VLMMethod(ChatClient(VLMConfig.from_env(**options)), prompt=prompt)
    except TypeError as e:  # an option the method does not take
        raise ConfigError(f"method {name!r}: {e}") from None
    raise ConfigError(f"unknown SP method {name!r}; expected one of: {', '.join(METHOD_NAMES)}")
