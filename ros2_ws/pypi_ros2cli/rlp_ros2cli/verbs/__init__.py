"""One module per `ros2` verb, each with add_arguments(parser) and main(args)."""
