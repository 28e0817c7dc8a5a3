int  misformatted( int a ){return a;}
