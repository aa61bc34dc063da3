# Streaming: not yet built
