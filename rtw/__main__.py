from rtw.cli import main

raise SystemExit(main())
