# buf lint and buf breaking for the API (run as ctest tests: proto/CMakeLists.txt).
version: v2
lint:
  use:
    - STANDARD
  ignore:
    # Standard definitions copied from their owners (gRPC, Google): their
    # names are fixed by the protocols they describe, not ours to restyle.
    - grpc
    - google
  # Exceptions inside materialgan/v1 are marked at each existing element
  # (buf:lint:ignore comments, each with its reason) so new ones follow the
  # defaults.
breaking:
  use:
    - FILE
  except:
    # api-baseline.binpb is the API before the language packaging options
    # existed; setting them for the first time is not a client break. Check
    # them again once a later baseline (the first release) carries them.
    - FILE_SAME_GO_PACKAGE
    - FILE_SAME_JAVA_PACKAGE
    - FILE_SAME_JAVA_MULTIPLE_FILES
    - FILE_SAME_CSHARP_NAMESPACE
    - FILE_SAME_OBJC_CLASS_PREFIX
    - FILE_SAME_PHP_NAMESPACE
