"""A trained network run by ONNX Runtime instead of torch: the same function, exported once
in memory when the placer is made. On a CPU without bf16 it is the faster of the two for
EfficientNet-Lite's many depthwise layers (the placer's 240 x 320 frame took 0.73x the
frozen TorchScript graph's time on 2 cores of an AMD EPYC, fp32; `benchmarks/model.py`,
part placer)."""

import io
import warnings

import numpy as np
import onnxruntime
import torch

OPSET = 17


class OnnxNetwork:
    """`model` (image batch, conditions) -> logits, as an ONNX Runtime session. Exported for
    one image at the size of `image` (the model's input size) and run image by image: a
    graph with a free batch size ran 1.35x slower (2 cores of an AMD EPYC)."""

    def __init__(self, model: torch.nn.Module, image: torch.Tensor, condition: torch.Tensor):
        graph = io.BytesIO()
        with warnings.catch_warnings():  # the exporter's notes on traced shape checks
            warnings.simplefilter("ignore")
            torch.onnx.export(model, (image[:1], condition[:1]), graph, dynamo=False,
                              opset_version=OPSET, input_names=["image", "condition"],
                              output_names=["logits"])
        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = torch.get_num_threads()  # as torch would use
        options.inter_op_num_threads = 1
        # Threads that spin between calls take the cores from the simulation around them.
        options.add_session_config_entry("session.intra_op.allow_spinning", "0")
        self.session = onnxruntime.InferenceSession(graph.getvalue(), options,
                                                    providers=["CPUExecutionProvider"])

    def __call__(self, image: torch.Tensor, condition: torch.Tensor) -> torch.Tensor:
        images = image.contiguous().numpy()
        conditions = condition.contiguous().numpy()
        return torch.from_numpy(np.concatenate([
            self.session.run(None, {"image": images[i:i + 1], "condition": conditions[i:i + 1]})[0]
            for i in range(len(images))]))
