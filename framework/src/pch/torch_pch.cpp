// Carrier of the precompiled LibTorch header (<torch/torch.h>) that other targets reuse.
