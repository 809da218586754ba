"""Networks: the attention-enhanced InceptionTime of the paper (§3) and its autoencoder variant.

Every module here imports torch at import time, but tsai only when a backbone is built
(:mod:`axionml.models.backbone`), so ``import axionml`` stays light.
"""
