"""A network run by ONNX Runtime instead of torch: the same function, exported once in
memory. On a CPU without bf16 it is the faster of the two for EfficientNet-Lite's many
depthwise layers: on 2 cores of an AMD EPYC, fp32, the placer's 240 x 320 frame took 0.73x
the frozen TorchScript graph's time and the shipped recipe's training step, with the frozen
encoder run here, about 0.86x torch's (`benchmarks/model.py`, parts placer and
recipe_training; the training loop with its data path 0.95x)."""

import io
import warnings

import numpy as np
import onnxruntime
import torch

OPSET = 17


class OnnxNetwork:
    """`module` as an ONNX Runtime session, exported for the batch size and shapes of
    `examples` (its inputs) and run in chunks of that batch size: a graph with a free batch
    size ran 1.35x slower for one image (2 cores of an AMD EPYC). Called as the module is,
    without autograd: one tensor out, or a list where the module returns several."""

    def __init__(self, module: torch.nn.Module, *examples: torch.Tensor):
        graph = io.BytesIO()
        self.names = [f"input{i}" for i in range(len(examples))]
        with warnings.catch_warnings():  # the exporter's notes on traced shape checks
            warnings.simplefilter("ignore")
            torch.onnx.export(module, tuple(t.contiguous() for t in examples), graph,
                              dynamo=False, opset_version=OPSET, input_names=self.names)
        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = torch.get_num_threads()  # as torch would use
        options.inter_op_num_threads = 1
        # Threads that spin between calls take the cores from the simulation around them.
        options.add_session_config_entry("session.intra_op.allow_spinning", "0")
        self.session = onnxruntime.InferenceSession(graph.getvalue(), options,
                                                    providers=["CPUExecutionProvider"])
        self.batch = len(examples[0])

    def __call__(self, *inputs: torch.Tensor) -> torch.Tensor | list[torch.Tensor]:
        arrays = [t.detach().contiguous().numpy() for t in inputs]
        if len(arrays[0]) % self.batch:
            raise ValueError(f"a batch of {len(arrays[0])}: this graph takes multiples of "
                             f"{self.batch}")
        chunks = [self.session.run(None, {name: a[i:i + self.batch]
                                          for name, a in zip(self.names, arrays)})
                  for i in range(0, len(arrays[0]), self.batch)]
        outputs = [torch.from_numpy(np.concatenate(parts)) for parts in zip(*chunks)]
        return outputs[0] if len(outputs) == 1 else outputs
