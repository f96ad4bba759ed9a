# Codec tests: level codecs, Laplacian pyramid, storage allocation, .rfpack.
