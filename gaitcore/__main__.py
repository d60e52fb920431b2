from gaitcore.cli import main

raise SystemExit(main())
