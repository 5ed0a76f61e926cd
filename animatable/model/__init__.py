"""The Make-It-Animatable network: shape encoder, weight and bone decoders, structure-aware transformer, losses."""
