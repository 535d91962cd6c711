"""The numerical core: plain arrays in, arrays out, batched (numpy and scipy only).

Nothing here knows about files, reports or charts; every layer above calls into it.
"""
