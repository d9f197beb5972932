# No link fault: the proxy is transparent (the baseline of the link rows).
all: {}
